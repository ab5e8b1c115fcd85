#pragma once
// The generated C wire types (idl/socnav.idl) under C++ names, with their topic descriptors and
// default topic names for Topic<T>.

#include <dds/dds.h>

#include "idl/socnav.h"

namespace socnav::wire {

using TransitionBatch = socnav_wire_TransitionBatch;
using Watermark = socnav_wire_Watermark;
using EpisodeResult = socnav_wire_EpisodeResult;
using StatValue = socnav_wire_StatValue;
using Stats = socnav_wire_Stats;
using RequestHeader = socnav_wire_RequestHeader;
using SampleRequest = socnav_wire_SampleRequest;
using ScanFrame = socnav_wire_ScanFrame;
using SampledTransition = socnav_wire_SampledTransition;
using ImaginedTransition = socnav_wire_ImaginedTransition;
using ImaginedBatch = socnav_wire_ImaginedBatch;
using SampleReply = socnav_wire_SampleReply;
using PolicyWeights = socnav_wire_PolicyWeights;

}  // namespace socnav::wire

namespace socnav::common::dds {

// Specialized for every topic type: its descriptor and the topic name every process uses.
template <class T>
struct TopicTraits;

#define SOCNAV_DDS_TOPIC(type, topic_name)                                                   \
  template <>                                                                                \
  struct TopicTraits<socnav_wire_##type> {                                                   \
    static const dds_topic_descriptor_t* Descriptor() { return &socnav_wire_##type##_desc; } \
    static constexpr const char* kName = topic_name;                                         \
  }

SOCNAV_DDS_TOPIC(TransitionBatch, "socnav_transitions");
SOCNAV_DDS_TOPIC(Watermark, "socnav_watermarks");
SOCNAV_DDS_TOPIC(EpisodeResult, "socnav_episode_results");
SOCNAV_DDS_TOPIC(Stats, "socnav_stats");
SOCNAV_DDS_TOPIC(SampleRequest, "socnav_sample_requests");
SOCNAV_DDS_TOPIC(SampleReply, "socnav_sample_replies");
SOCNAV_DDS_TOPIC(PolicyWeights, "socnav_policy_weights");
SOCNAV_DDS_TOPIC(ImaginedBatch, "socnav_imagined");

#undef SOCNAV_DDS_TOPIC

}  // namespace socnav::common::dds
