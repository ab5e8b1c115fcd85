#pragma once
// A DDS domain created from a generated Cyclone config, and a participant on it.

#include <cstdint>
#include <string>

#include "common/dds/cyclone_config.h"
#include "common/dds/entity.h"

namespace socnav::common::dds {

// One domain instance in this process, configured by XML (not by CYCLONEDDS_URI). Deleting it
// deletes every participant, topic, reader and writer on it. One per domain id per process.
class Domain {
 public:
  // Creates domain `options.domain_id` from CycloneXml(options); throws DdsError (a bad config
  // or a receive buffer the kernel refuses: see CheckReceiveBuffer).
  explicit Domain(const CycloneOptions& options);
  // Creates domain `id` from the configuration document `xml`; throws DdsError.
  Domain(uint32_t id, const std::string& xml);

  uint32_t id() const { return id_; }
  dds_entity_t handle() const { return entity_.handle(); }

 private:
  uint32_t id_;
  Entity entity_;
};

// A participant on a Domain that must outlive it.
class Participant {
 public:
  // Creates a participant on `domain`; throws DdsError.
  explicit Participant(const Domain& domain);

  dds_entity_t handle() const { return entity_.handle(); }

 private:
  Entity entity_;
};

}  // namespace socnav::common::dds
