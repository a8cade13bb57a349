// SPDX-License-Identifier: Apache-2.0
#include "roots/supervisor.h"

#include <cstdio>
#include <fstream>

#include "pirouette/common/log.h"
#include "pirouette/hal/mqtt/mqtt_status.h"
#include "pirouette/socketcan/sinks.h"
#include "pirouette/udp/osc_sink.h"

#include "loop.h"
#include "loop_pipeline.h"
#include "roots/device_retry.h"
#include "roots/model_trial.h"

namespace pirouette::firmware {

namespace {
constexpr int64_t kStatusPeriodNs = 1'000'000'000;
static_assert(FrameLoop::kHistograms == hal::StatusRecord::kStages,
	      "the status record's stages are the loop's: acquire .. publish, frame");
} // namespace

Supervisor::Supervisor() = default;

Supervisor::~Supervisor() = default;

bool Supervisor::init(const FirmwareConfig &cfg, int64_t nowNs, const std::string *cameraNames, int cameraCount,
		      socketcan::SocketCanSink *can, socketcan::CandumpSink *candump, char modelSlot,
		      bool signatureVerified, std::string *error)
{
	record_.cameraCount =
		uint8_t(cameraCount < hal::StatusRecord::kMaxCameras ? cameraCount : hal::StatusRecord::kMaxCameras);
	for (int i = 0; i < record_.cameraCount; ++i)
		std::snprintf(record_.cameras[i].name, sizeof(record_.cameras[i].name), "%s", cameraNames[i].c_str());
	if (Status s = notify_.init(); !s) {
		*error = std::string("systemd notification: ") + s.message();
		return false;
	}
	can_ = can;
	candump_ = candump;
	startNs_ = lastStatusNs_ = nowNs;
	record_.modelSlot = modelSlot;
	record_.signatureState = signatureVerified ? 1 : 0;
	if (cfg.mqtt.enabled) {
		mqtt::MqttConfig mc;
		mc.host = cfg.mqtt.host;
		mc.port = cfg.mqtt.port;
		mc.boxId = cfg.mqtt.boxId;
		mc.username = cfg.mqtt.username;
		mc.keepaliveS = cfg.mqtt.keepaliveS;
		if (!cfg.mqtt.passwordFile.empty()) {
			std::ifstream f(cfg.mqtt.passwordFile);
			if (!f || !std::getline(f, mc.password)) {
				*error = "outputs.mqtt.password_file: cannot read " + cfg.mqtt.passwordFile;
				return false;
			}
		}
		mqtt_ = std::make_unique<mqtt::MqttStatusSink>();
		if (Status s = mqtt_->init(mc, error); !s)
			return false;
		PLOG(Loop, Info, "status: MQTT %s on %s:%d", mqtt_->statusTopic().c_str(), mc.host.c_str(), mc.port);
	}
	return true;
}

void Supervisor::modelImage(uint32_t schemaVersion, const uint8_t sha256[32], uint64_t createdUnixS)
{
	record_.modelVersion = schemaVersion;
	record_.modelCreatedS = createdUnixS;
	for (int i = 0; i < 8; ++i)
		std::snprintf(record_.modelId + 2 * i, 3, "%02x", sha256[i]);
}

void Supervisor::watchDevices(RetryingCamera *const *cams, int n, std::function<hal::DeviceState()> trigger)
{
	for (int i = 0; i < n && i < hal::StatusRecord::kMaxCameras; ++i)
		cams_[size_t(i)] = cams[i];
	triggerState_ = std::move(trigger);
}

void Supervisor::tick(int64_t nowNs, const FrameLoop &loop, TrackingPipeline &pipeline)
{
	const LoopCounters &c = loop.counters();
	const uint64_t frames = loop.framesDone();
	if (!ready_ && frames > 0) {
		ready_ = true;
		(void)notify_.ready();
		lastStatusNs_ = nowNs - kStatusPeriodNs; // the first record at once: the box is up
	}
	// Progress: a processed frame set, or the loop's trigger wait coming back
	// (a box without a trigger is alive and says so in its status).
	const uint64_t progress = frames + c.edgeTimeouts + c.triggerErrors;
	if (progress != lastProgress_) {
		lastProgress_ = progress;
		(void)notify_.watchdog(nowNs);
	}
	if (mqtt_) {
		for (mqtt::Command cmd = mqtt_->pollCommand(); cmd != mqtt::Command::None; cmd = mqtt_->pollCommand()) {
			if (cmd == mqtt::Command::PublishStatus)
				lastStatusNs_ = nowNs - kStatusPeriodNs;
			else if (cmd == mqtt::Command::RelearnBackground) {
				PLOG(Loop, Info, "status: command relearn-background: learning the background again");
				pipeline.requestRelearn();
			}
		}
	}
	if (relearn_ && relearn_->exchange(false)) {
		PLOG(Loop, Info, "SIGUSR1: learning the background again");
		pipeline.requestRelearn();
	}
	if (trial_ && trial_->state() == ModelTrial::State::Trial) {
		trial_->tick(frames > c.processErrors ? frames - c.processErrors : 0);
		if (trial_->state() == ModelTrial::State::Confirmed && record_.modelState == 1)
			record_.modelState = 0;
	}
	if (nowNs - lastStatusNs_ >= kStatusPeriodNs)
		publish(nowNs, loop, pipeline);
}

void Supervisor::publish(int64_t nowNs, const FrameLoop &loop, const TrackingPipeline &pipeline)
{
	const LoopCounters &c = loop.counters();
	const uint64_t frames = loop.framesDone();
	hal::StatusRecord &r = record_;
	const double dt = double(nowNs - lastStatusNs_) * 1e-9;
	r.publishNs = nowNs;
	r.uptimeS = uint64_t((nowNs - startNs_) / 1'000'000'000);
	r.fps = dt > 0 ? float(double(frames - lastFrames_) / dt) : 0.f;
	lastFrames_ = frames;
	lastStatusNs_ = nowNs;
	r.frames = frames;
	r.deadlineMisses = c.deadlineMisses;
	r.droppedSets = c.droppedSets;
	r.lostFrames = pipeline.counters().lostFrames;
	r.sinkErrors = c.sinkErrors;
	// Per stage: p50 / p99 of this period's samples (0 when none came, e.g.
	// without a trigger).
	for (int i = 0; i < hal::StatusRecord::kStages; ++i) {
		loop.stageHistogram(i).snapshot(stagesNow_[size_t(i)]);
		const StageHistogram::Period p =
			StageHistogram::period(stagesBefore_[size_t(i)], stagesNow_[size_t(i)]);
		r.stages[i].p50Ms = float(double(p.p50Ns) * 1e-6);
		r.stages[i].p99Ms = float(double(p.p99Ns) * 1e-6);
		stagesBefore_[size_t(i)] = stagesNow_[size_t(i)];
	}
	const frameset::FrameSetStats &fs = loop.frameSetStats();
	r.skippedTriggerSlots = fs.triggerGaps;
	// A camera is present when it delivered at least half of this period's
	// frame sets.
	bool degraded = false;
	const uint64_t sets = fs.sets - lastSets_;
	for (int i = 0; i < r.cameraCount; ++i) {
		hal::CameraHealth &h = r.cameras[i];
		const uint64_t missing = fs.missing[size_t(i)];
		h.device = cams_[size_t(i)] ? cams_[size_t(i)]->deviceState() : hal::DeviceState::Ok;
		h.reconnects = cams_[size_t(i)] ? cams_[size_t(i)]->reconnects() : 0;
		h.present =
			h.device == hal::DeviceState::Ok && sets > 0 && 2 * (missing - lastMissing_[size_t(i)]) <= sets;
		h.dropped = missing;
		h.late = fs.stale[size_t(i)];
		h.delivered = fs.sets > missing ? fs.sets - missing : 0;
		lastMissing_[size_t(i)] = missing;
		degraded = degraded || h.device != hal::DeviceState::Ok || (sets > 0 && !h.present);
	}
	lastSets_ = fs.sets;
	r.trigger = triggerState_ ? triggerState_() : hal::DeviceState::Ok;
	if (can_) {
		const socketcan::CanSinkState cs = can_->state();
		r.canState = cs == socketcan::CanSinkState::BusOff ? 2 : cs == socketcan::CanSinkState::Open ? 0 : 4;
		r.canDrops = can_->stats().framesDropped;
		degraded = degraded || r.canState == 4;
	} else
		r.canState = candump_ ? 0 : 3;
	degraded = degraded || r.trigger != hal::DeviceState::Ok;
	if (loop.triggerLost())
		r.state = hal::BoxState::NoTrigger;
	else if (frames == 0 || pipeline.state() == evidence::EvidenceState::Learning)
		r.state = frames == 0 ? hal::BoxState::Starting : hal::BoxState::LearningBackground;
	else if (degraded)
		r.state = hal::BoxState::Degraded;
	else
		r.state = pipeline.tracking() ? hal::BoxState::Tracking : hal::BoxState::Lost;
	records_++;
	std::snprintf(text_, sizeof(text_), "%s, %.1f fps, %llu frames, %llu deadline misses, %llu lost",
		      hal::boxStateName(r.state), double(r.fps), (unsigned long long)frames,
		      (unsigned long long)r.deadlineMisses, (unsigned long long)r.lostFrames);
	(void)notify_.status(text_);
	if (mqtt_ && mqtt_->connected())
		(void)mqtt_->publish(r);
	if (can_)
		(void)can_->publishStatus(r);
	if (candump_)
		(void)candump_->publishStatus(r);
	if (osc_)
		(void)osc_->publishStatus(r);
	if (onStatus_)
		onStatus_(r);
}

void Supervisor::stop()
{
	(void)notify_.stopping();
	if (mqtt_)
		mqtt_->close();
}

} // namespace pirouette::firmware
