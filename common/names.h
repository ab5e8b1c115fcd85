#pragma once
// The names processes, the monitor and tests share: the replay's tables and the Stats value
// names per role (docs/ARCHITECTURE.md §2, Stats). A process publishes more than these; these are
// the ones something else reads.

namespace socnav::common {

// The replay's tables (SampleRequest.table): real transitions and imagined ones.
inline constexpr char kEnvTable[] = "env";
inline constexpr char kModelTable[] = "model";

// Shown by the monitor for any role that reports them.
namespace stat_names {
inline constexpr char kStepsPerS[] = "steps_per_s";
inline constexpr char kInsertsPerS[] = "inserts_per_s";
inline constexpr char kSamplesPerS[] = "samples_per_s";
inline constexpr char kUpdatesPerS[] = "updates_per_s";               // the learner's
inline constexpr char kUpdatesPerEnvStep[] = "updates_per_env_step";  // G as held (learner)
inline constexpr char kQueuePrefix[] = "queue_";  // each queue_<name> shows as <name>=<value>
inline constexpr char kPolicyVersion[] = "policy_version";
inline constexpr char kPolicyLag[] = "policy_lag";
// Every process's: how often its supervisor restarted it (SOCNAV_RESTARTS; StatsPublisher).
inline constexpr char kRestarts[] = "restarts";
}  // namespace stat_names

// Role "replay".
namespace replay_stats {
using stat_names::kInsertsPerS;
using stat_names::kSamplesPerS;
inline constexpr char kModelInsertsPerS[] = "model_inserts_per_s";
inline constexpr char kEnvItems[] = "env_items";
inline constexpr char kEnvBytes[] = "env_bytes";
inline constexpr char kModelItems[] = "model_items";
inline constexpr char kModelBytes[] = "model_bytes";
inline constexpr char kBatches[] = "batches";
inline constexpr char kDuplicates[] = "duplicate_batches";
inline constexpr char kDroppedPrefix[] = "dropped_";  // + reason kind; also "dropped_total"
inline constexpr char kImaginedBatches[] = "imagined_batches";
// Malformed imagined items, all kinds; "dropped_imagined_" + kind per reason kind.
inline constexpr char kDroppedImagined[] = "dropped_imagined";
inline constexpr char kReorderHeld[] = "reorder_held";          // batches waiting for a gap now
inline constexpr char kReorderOverflow[] = "reorder_overflow";  // held batches dropped (resent)
inline constexpr char kWatermarks[] = "watermarks";
inline constexpr char kRequests[] = "requests";
inline constexpr char kRequestErrors[] = "request_errors";
inline constexpr char kRecoveredRecords[] = "recovery_records";
inline constexpr char kRecoveredSegments[] = "recovery_segments";
inline constexpr char kTornTailBytes[] = "recovery_torn_tail_bytes";
inline constexpr char kCorruptRecords[] = "recovery_corrupt_records";
}  // namespace replay_stats

// Role "learner".
namespace learner_stats {
inline constexpr char kUpdates[] = "updates";
using stat_names::kPolicyVersion;
using stat_names::kUpdatesPerEnvStep;
using stat_names::kUpdatesPerS;
inline constexpr char kCriticLoss[] = "critic_loss";
inline constexpr char kActorLoss[] = "actor_loss";
// Share of the actor's pre-tanh outputs on its last batch past tanh's flat tails (|u| > 3).
inline constexpr char kActorSaturation[] = "actor_saturation";
inline constexpr char kMeanQ[] = "mean_q";
// Mean Q1 and mean |Q1 - TD target| over the real and over the imagined rows of the last batch.
inline constexpr char kMeanQReal[] = "mean_q_real";
inline constexpr char kMeanQImagined[] = "mean_q_imagined";
inline constexpr char kTdErrorReal[] = "td_error_real";
inline constexpr char kTdErrorImagined[] = "td_error_imagined";
inline constexpr char kSkipped[] = "skipped";  // updates refused by the NaN guard
inline constexpr char kEnvInserts[] = "env_inserts";
inline constexpr char kRealItems[] = "real_items";
inline constexpr char kImaginedItems[] = "imagined_items";
inline constexpr char kImaginedDropped[] = "imagined_dropped";
inline constexpr char kModelUnavailable[] = "model_unavailable";
inline constexpr char kModelWaits[] = "model_waits";
inline constexpr char kEnvErrors[] = "env_errors";
inline constexpr char kMalformedReplies[] = "malformed_replies";
inline constexpr char kSampleWaitMs[] = "sample_wait_ms";
inline constexpr char kCheckpoints[] = "checkpoints";
inline constexpr char kEvaluations[] = "evaluations";
// The best evaluation so far (mean success % over scenarios) and its update count; published
// once there is one (docs/results-guide.md, the best checkpoint).
inline constexpr char kBestSuccess[] = "best_success";
inline constexpr char kBestUpdates[] = "best_updates";
}  // namespace learner_stats

// The learner's best checkpoint, in its checkpoint folder (the learner writes it; socnav-eval
// and socnav-robot read it for --checkpoint best).
inline constexpr char kBestCheckpointFile[] = "best.bundle";

// Role "actor".
namespace actor_stats {
using stat_names::kPolicyVersion;
using stat_names::kStepsPerS;
inline constexpr char kEnvSteps[] = "env_steps";
inline constexpr char kEpisodes[] = "episodes";
inline constexpr char kUnackedBatches[] = "unacked_batches";
inline constexpr char kHeldSteps[] = "held_steps";
inline constexpr char kResentBatches[] = "resent_batches";
inline constexpr char kResendTimeouts[] = "resend_timeouts";
inline constexpr char kRefusedWatermarks[] = "refused_watermarks";
inline constexpr char kAgentSteps[] = "agent_steps";
inline constexpr char kSentBatches[] = "sent_batches";
// The replay's newest watermark for this actor: every batch up to it is stored.
inline constexpr char kAcknowledgedSequence[] = "acknowledged_sequence";
inline constexpr char kWeightsRejected[] = "weights_rejected";
}  // namespace actor_stats

// Role "robot".
namespace robot_stats {
using stat_names::kPolicyVersion;
inline constexpr char kTicks[] = "ticks";
inline constexpr char kMissedDeadlines[] = "missed_deadlines";
inline constexpr char kMaxTickMs[] = "max_tick_ms";
inline constexpr char kEpisodes[] = "episodes";
inline constexpr char kSwaps[] = "swaps";
inline constexpr char kLastSwapLatencyMs[] = "last_swap_latency_ms";
inline constexpr char kMaxSwapLatencyMs[] = "max_swap_latency_ms";
inline constexpr char kSenseMsPerTick[] = "sense_ms_per_tick";
inline constexpr char kPolicyMsPerTick[] = "policy_ms_per_tick";
inline constexpr char kActuateMsPerTick[] = "actuate_ms_per_tick";
inline constexpr char kMaxSenseMs[] = "max_sense_ms";
inline constexpr char kMaxPolicyMs[] = "max_policy_ms";
inline constexpr char kMaxActuateMs[] = "max_actuate_ms";
inline constexpr char kMaxWakeLateMs[] = "max_wake_late_ms";  // the control thread's worst wake
inline constexpr char kRealtime[] = "realtime";               // 1: SCHED_FIFO control thread
inline constexpr char kMemoryLocked[] = "memory_locked";      // 1: mlockall took
inline constexpr char kWeightsRejected[] = "weights_rejected";
inline constexpr char kWeightsStale[] = "weights_stale";
}  // namespace robot_stats

// Role "modelserver".
namespace modelserver_stats {
using stat_names::kPolicyVersion;
inline constexpr char kModelVersion[] = "model_version";
inline constexpr char kTrainings[] = "trainings";
inline constexpr char kHoldoutLoss[] = "holdout_loss";
inline constexpr char kPredictionMse[] = "prediction_mse";
inline constexpr char kImaginedTotal[] = "imagined_total";
inline constexpr char kImaginedPerS[] = "imagined_per_s";
inline constexpr char kRolloutLength[] = "rollout_length";
inline constexpr char kEnvInserts[] = "env_inserts";
inline constexpr char kWeightsRejected[] = "weights_rejected";  // unsigned, foreign-signed or bad
}  // namespace modelserver_stats

}  // namespace socnav::common
