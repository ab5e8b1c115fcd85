#include "common/dds/participant.h"

#include "common/dds/dds_error.h"

namespace socnav::common::dds {

Domain::Domain(const CycloneOptions& options) : Domain(options.domain_id, CycloneXml(options)) {}

Domain::Domain(uint32_t id, const std::string& xml)
    : id_(id),
      entity_(Check(dds_create_domain(id, xml.c_str()),
                    "dds_create_domain(" + std::to_string(id) + ")")) {}

Participant::Participant(const Domain& domain)
    : entity_(Check(dds_create_participant(domain.id(), nullptr, nullptr),
                    "dds_create_participant(" + std::to_string(domain.id()) + ")")) {}

}  // namespace socnav::common::dds
