#include "common/dds/reader_core.h"

#include "common/dds/dds_error.h"

namespace socnav::common::dds {

ReaderCore::ReaderCore(dds_entity_t participant, dds_entity_t topic, const dds_qos_t* qos,
                       const std::string& topic_name)
    : reader_(Check(dds_create_reader(participant, topic, qos, nullptr),
                    "dds_create_reader(" + topic_name + ")")),
      condition_(Check(dds_create_readcondition(reader_.handle(), DDS_ANY_STATE),
                       "dds_create_readcondition(" + topic_name + ")")),
      waitset_(Check(dds_create_waitset(participant), "dds_create_waitset")) {
  Check(dds_waitset_attach(waitset_.handle(), condition_.handle(), 0), "dds_waitset_attach");
}

bool ReaderCore::WaitForData(std::chrono::nanoseconds timeout) const {
  return Check(dds_waitset_wait(waitset_.handle(), nullptr, 0, timeout.count()),
               "dds_waitset_wait") > 0;
}

uint32_t ReaderCore::Take(void** buf, dds_sample_info_t* infos, uint32_t max) const {
  return static_cast<uint32_t>(Check(dds_take(handle(), buf, infos, max, max), "dds_take"));
}

}  // namespace socnav::common::dds
