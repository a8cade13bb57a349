// SPDX-License-Identifier: Apache-2.0
#pragma once

// What runs beside the frame loop on the run's own (non-realtime) thread:
// the service manager's notifications (READY=1 after the first processed
// frame set, WATCHDOG=1 while the loop makes progress, STATUS= once per
// second) and the 1 Hz health record (hal::StatusRecord) to MQTT (when
// configured), OSC and as the CAN PIR_STATUS frame. tick() is called every
// few ms of the run; it reads the loop's counters (plain 64-bit loads while
// the loop thread writes them: a status figure may be one frame old) and its
// stage histograms (the per-stage p50 / p99 of the period since the last
// record).

#include <array>
#include <atomic>
#include <functional>
#include <memory>
#include <string>

#include "pirouette/hal/status.h"

#include "config.h"
#include "service_notify.h"
#include "stage_histogram.h"

namespace pirouette::udp {
class OscSink;
}
namespace pirouette::mqtt {
class MqttStatusSink;
}
namespace pirouette::socketcan {
class CandumpSink;
class SocketCanSink;
} // namespace pirouette::socketcan

namespace pirouette::firmware {

class FrameLoop;
class TrackingPipeline;
class RetryingCamera;
class ModelTrial;

class Supervisor
{
public:
	Supervisor();
	~Supervisor();
	// The notifier and, when cfg.mqtt.enabled, the MQTT sink (a broker that
	// is down is retried in the background, not an error). can / candump:
	// the pose sinks that also carry the status frame (either may be null).
	// cameraNames: the rig's camera names, in the loop's camera order.
	bool init(const FirmwareConfig &cfg, int64_t nowNs, const std::string *cameraNames, int cameraCount,
		  socketcan::SocketCanSink *can, socketcan::CandumpSink *candump, char modelSlot,
		  bool signatureVerified, std::string *error);
	// The devices' own states (reconnecting cameras, the trigger line):
	// cams[i] may be null (a board without reconnection), trigger may be empty.
	void watchDevices(RetryingCamera *const *cams, int n, std::function<hal::DeviceState()> trigger);
	// The model's trial (confirmed from the loop's counters at tick()) and
	// the state at start (hal::StatusRecord::modelState).
	void watchModel(ModelTrial *trial, uint8_t modelState)
	{
		trial_ = trial;
		record_.modelState = modelState;
	}
	// Which image runs: its schema version, SHA-256 and creation time.
	void modelImage(uint32_t schemaVersion, const uint8_t sha256[32], uint64_t createdUnixS);
	// The OSC sink that also carries the record (<root>/status bundle).
	void sendOsc(udp::OscSink *osc) { osc_ = osc; }
	// Called with each record after it is sent.
	void onStatus(std::function<void(const hal::StatusRecord &)> f) { onStatus_ = std::move(f); }
	// relearn (optional): set from a signal handler (SIGUSR1); taken and
	// cleared here, like the MQTT command relearn-background.
	void relearnFlag(std::atomic<bool> *relearn) { relearn_ = relearn; }
	void tick(int64_t nowNs, const FrameLoop &loop, TrackingPipeline &pipeline);
	void stop(); // STOPPING=1, MQTT "offline"

	const hal::StatusRecord &last() const { return record_; }
	uint64_t statusRecords() const { return records_; }

private:
	void publish(int64_t nowNs, const FrameLoop &loop, const TrackingPipeline &pipeline);

	ServiceNotifier notify_;
	std::unique_ptr<mqtt::MqttStatusSink> mqtt_;
	socketcan::SocketCanSink *can_ = nullptr;
	socketcan::CandumpSink *candump_ = nullptr;
	hal::StatusRecord record_{};
	std::array<RetryingCamera *, hal::StatusRecord::kMaxCameras> cams_{};
	std::function<hal::DeviceState()> triggerState_;
	ModelTrial *trial_ = nullptr;
	udp::OscSink *osc_ = nullptr;
	std::atomic<bool> *relearn_ = nullptr;
	std::function<void(const hal::StatusRecord &)> onStatus_;
	int64_t startNs_ = 0, lastStatusNs_ = 0;
	uint64_t lastFrames_ = 0, lastProgress_ = 0, records_ = 0, lastSets_ = 0;
	std::array<uint64_t, hal::StatusRecord::kMaxCameras> lastMissing_{};
	// The loop's stage histograms at the last record: the next record's
	// p50 / p99 are over what was added since.
	std::array<StageHistogram::Snapshot, hal::StatusRecord::kStages> stagesBefore_{}, stagesNow_{};
	bool ready_ = false;
	char text_[160] = {};
};

} // namespace pirouette::firmware
