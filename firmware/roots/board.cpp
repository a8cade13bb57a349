// SPDX-License-Identifier: Apache-2.0
#include "roots/board.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "pirouette/common/log.h"
#include "pirouette/image/image.h"
#include "pirouette/image/slots.h"
#include "pirouette/model/model.h"
#include "pirouette/socketcan/can_io.h"
#include "pirouette/socketcan/sinks.h"
#include "pirouette/udp/osc_sink.h"
#include "pirouette/udp/udp_io.h"

#include "loop_pipeline.h"
#include "roots/device_retry.h"
#include "roots/model_trial.h"
#include "roots/supervisor.h"
#include "roots/trackers.h"

namespace pirouette::firmware {

namespace {

// Counts what each sink was given and what it refused (FrameLoop only keeps
// the total of sink errors).
class CountingSink final : public hal::PoseSink
{
public:
	hal::PoseSink *inner = nullptr;
	uint64_t published = 0, errors = 0, tracked = 0;
	const char *name() const override { return inner->name(); }
	Status publish(const hal::PoseMessage &p) override
	{
		const Status s = inner->publish(p);
		published++;
		tracked += (p.status & hal::kPoseTracking) ? 1 : 0;
		if (!s)
			errors++;
		return s;
	}
};

// tracker.public_key: the 64 hex digits themselves, or a file holding them
// (`pirouette model keygen` writes <prefix>.pub), like `pirouette model --pubkey`.
bool readPublicKey(const std::string &value, uint8_t out[image::kPublicKeySize], std::string *error)
{
	if (image::parseHexKey(value.c_str(), out, image::kPublicKeySize))
		return true;
	std::ifstream in(value);
	std::string text;
	if (!in || !std::getline(in, text)) {
		*error = "tracker.public_key: '" + value +
			 "' is neither 64 hex digits nor a readable key file (`pirouette model keygen` writes one)";
		return false;
	}
	if (!image::parseHexKey(text.c_str(), out, image::kPublicKeySize)) {
		*error =
			"tracker.public_key: " + value + ": expected one line of 64 hex digits (an Ed25519 public key)";
		return false;
	}
	return true;
}

// Median and p99 of per-frame samples (ns), nearest rank.
void summarise(std::vector<int64_t> &v, StageSummary &s)
{
	s.count = v.size();
	if (v.empty())
		return;
	std::sort(v.begin(), v.end());
	s.medianMs = double(v[v.size() / 2]) * 1e-6;
	s.p99Ms = double(v[std::min(v.size() - 1, size_t(double(v.size()) * 0.99))]) * 1e-6;
	s.maxMs = double(v.back()) * 1e-6;
}

// ---- the steps of a run ----

// The model image (one file or A/B slots, signature when a key is
// configured), loaded and checked once, straight into the bundle that tracks it.
bool loadModel(const FirmwareConfig &cfg, const RunOptions &opts, TrackerBundle &bundle, RunReport &rep,
	       std::string *error, image::SlotReport *slotsOut = nullptr)
{
	uint8_t key[image::kPublicKeySize];
	model::LoadOptions lo;
	if (!cfg.tracker.publicKey.empty()) {
		if (!readPublicKey(cfg.tracker.publicKey, key, error))
			return false;
		lo.publicKey = key;
	}
	std::string modelPath = !opts.modelPath.empty() ? opts.modelPath : cfg.tracker.model;
	model::LoadedModel &checked = bundle.loaded;
	if (opts.modelPath.empty() && !cfg.tracker.slotA.empty()) {
		image::SlotReport sr;
		if (Status s = model::loadModelFromSlots(cfg.tracker.slotA.c_str(), cfg.tracker.slotB.c_str(), lo,
							 checked, &sr);
		    !s) {
			*error = "model slots " + cfg.tracker.slotA + " / " + cfg.tracker.slotB + ": " + sr.reason;
			return false;
		}
		modelPath = checked.path();
		rep.modelSlot = sr.reason;
		rep.slotLetter = sr.active == 0 ? 'A' : sr.active == 1 ? 'B' : '-';
		if (slotsOut)
			*slotsOut = sr;
	} else if (modelPath.empty()) {
		*error = "no model: set tracker.model or tracker.slot_a/slot_b in the config, or pass --model";
		return false;
	} else {
		image::Diagnostic why;
		if (Status s = model::loadModel(modelPath.c_str(), lo, checked, &why); !s) {
			*error = why.message(); // names the file
			if (lo.publicKey && s.code() == -EPERM)
				*error += " (checked against tracker.public_key " + cfg.tracker.publicKey + ")";
			return false;
		}
	}
	rep.signatureChecked = checked.view().info().signatureChecked;
	rep.model = modelPath;
	return true;
}

// The tracker of the loaded model and the pipeline around it: either can
// refuse an image that verified (the tracker its defaults, the pipeline its
// blob shapes, e.g. fewer than the visitor calibration's two anchors).
bool startTracker(const FirmwareConfig &cfg, const common::Rig &rig, TrackerBundle &bundle, TrackingPipeline &pipeline,
		  hal::Clock &perfClock, RunReport &rep, std::string *error)
{
	TrackerOptions to;
	to.particles = cfg.tracker.particles;
	to.seed = cfg.tracker.seed;
	if (Status s = bundle.buildLoaded(float(rig.frameRateHz), to, error); !s)
		return false;
	PipelineConfig pc;
	pc.scorer = bundle.scorer;
	if (Status s = pipeline.init(rig, bundle.body, bundle.blobShapes(), *bundle.tracker, perfClock, pc); !s) {
		*error = bundle.loaded.path() + ": tracking pipeline: " + s.message();
		return false;
	}
	rep.tracker = bundle.tracker->name();
	rep.particles = bundle.tracker->particleCount();
	return true;
}

// The model, its tracker and the pipeline. With A/B slots (docs/deployment.md, "Update
// the model"): a slot whose trial run never confirmed is rejected first; the
// chosen slot, when on trial, is marked started; a chosen slot the tracker
// refuses is rejected when on trial, and the other slot is started instead.
// rep.modelState says whether the box runs on a fallback.
bool startModel(const FirmwareConfig &cfg, const common::Rig &rig, const RunOptions &opts,
		std::unique_ptr<TrackerBundle> &bundle, TrackingPipeline &pipeline, hal::Clock &perfClock,
		ModelTrial &trial, RunReport &rep, std::string *error)
{
	bundle = std::make_unique<TrackerBundle>();
	const bool slots = opts.modelPath.empty() && !cfg.tracker.slotA.empty();
	if (!slots)
		return loadModel(cfg, opts, *bundle, rep, error) &&
		       startTracker(cfg, rig, *bundle, pipeline, perfClock, rep, error);
	const std::string path[2] = { cfg.tracker.slotA, cfg.tracker.slotB };
	bool fallback = false;
	for (int i = 0; i < 2; ++i)
		if (readTrialMark(path[i]) == TrialMark::Started) {
			std::string why;
			if (!rejectSlot(path[i], &why))
				PLOG(Image, Error, "model: %s", why.c_str());
			rep.modelNotes.push_back(std::string("slot ") + char('A' + i) + " (" + path[i] +
						 ") rejected: its trial run never confirmed (moved to " +
						 rejectedPath(path[i]) + ")");
			fallback = true;
		}
	image::SlotReport sr;
	if (!loadModel(cfg, opts, *bundle, rep, error, &sr))
		return false;
	const int active = sr.active;
	const int other = 1 - active;
	if (sr.slot[other].present && !sr.slot[other].valid) {
		rep.modelNotes.push_back(std::string("slot ") + char('A' + other) +
					 " refused: " + sr.slot[other].why.message());
		fallback = true;
	}
	const bool onTrial = readTrialMark(path[active]) == TrialMark::Installed;
	if (onTrial && !trial.begin(path[active], cfg.tracker.trialFrames, error))
		return false;
	std::string why;
	if (startTracker(cfg, rig, *bundle, pipeline, perfClock, rep, &why)) {
		rep.modelState = fallback ? 2 : onTrial ? 1 : 0;
		return true;
	}
	// The tracker refused an image that verified: the other slot, if valid.
	rep.modelNotes.push_back(std::string("slot ") + char('A' + active) + " refused at start: " + why);
	if (onTrial) {
		trial = ModelTrial{};
		std::string e;
		if (!rejectSlot(path[active], &e))
			PLOG(Image, Error, "model: %s", e.c_str());
	}
	if (!sr.slot[other].valid) {
		*error = why + " (and slot " + char('A' + other) + " is not usable)";
		return false;
	}
	bundle = std::make_unique<TrackerBundle>();
	RunOptions one = opts;
	one.modelPath = path[other];
	if (!loadModel(cfg, one, *bundle, rep, error) ||
	    !startTracker(cfg, rig, *bundle, pipeline, perfClock, rep, error))
		return false;
	rep.slotLetter = char('A' + other);
	rep.modelSlot = std::string("slot ") + rep.slotLetter + " (fallback: slot " + char('A' + active) +
			" was refused at start)";
	rep.modelState = 2;
	return true;
}

// The sinks of the config (SocketCAN or candump, UDP/OSC), each behind a
// counting wrapper.
struct Outputs {
	socketcan::SystemCanIo canIo;
	udp::SystemUdpIo udpIo;
	std::unique_ptr<socketcan::CandumpSink> candump;
	std::unique_ptr<socketcan::SocketCanSink> can;
	std::unique_ptr<udp::OscSink> osc;
	std::array<CountingSink, kMaxSinks> counting{};
	std::array<hal::PoseSink *, kMaxSinks> sinks{};
	std::array<std::string, kMaxSinks> names{};
	int count = 0;
	void add(hal::PoseSink &s, std::string name)
	{
		counting[size_t(count)].inner = &s;
		sinks[size_t(count)] = &counting[size_t(count)];
		names[size_t(count)] = std::move(name);
		count++;
	}
};

bool buildOutputs(const FirmwareConfig &cfg, hal::Clock &clock, const BoardIo &io, Outputs &out, std::string *error)
{
	if (cfg.can.enabled && cfg.can.mode == CanOutput::Mode::Candump) {
		out.candump = std::make_unique<socketcan::CandumpSink>(clock, cfg.can.interface.c_str());
		if (Status s = out.candump->open(cfg.can.logPath.c_str()); !s) {
			*error = "candump log " + cfg.can.logPath + ": " + s.message();
			return false;
		}
		out.add(*out.candump, "candump " + cfg.can.logPath);
	}
	if (cfg.can.enabled && cfg.can.mode == CanOutput::Mode::SocketCan) {
		socketcan::CanSinkOptions co;
		snprintf(co.interface, sizeof(co.interface), "%s", cfg.can.interface.c_str());
		// A board that reconnects its devices starts without an absent
		// interface too; the device retrier reopens it off the frame path.
		co.backgroundReopen = io.retryDevices;
		out.can = std::make_unique<socketcan::SocketCanSink>(io.canIo ? *io.canIo : out.canIo, clock, co);
		if (Status s = io.retryDevices ? out.can->openOrRecover() : out.can->open(); !s) {
			*error = "CAN interface " + cfg.can.interface + ": " + s.message() +
				 " (bring it up with `ip link set " + cfg.can.interface + " up type can bitrate " +
				 std::to_string(cfg.can.bitrate) + "`)";
			return false;
		}
		out.add(*out.can, "socketcan " + cfg.can.interface);
	}
	if (cfg.osc.enabled) {
		udp::OscSinkOptions oo;
		oo.schema = cfg.osc.schema == OscOutput::Schema::Vmc ? udp::OscSinkOptions::Schema::Vmc
								     : udp::OscSinkOptions::Schema::Pirouette;
		snprintf(oo.host, sizeof(oo.host), "%s", cfg.osc.host.c_str());
		oo.port = cfg.osc.port;
		oo.multicastTtl = cfg.osc.multicastTtl;
		snprintf(oo.multicastInterface, sizeof(oo.multicastInterface), "%s",
			 cfg.osc.multicastInterface.c_str());
		out.osc = std::make_unique<udp::OscSink>(out.udpIo, clock, oo);
		if (Status s = out.osc->open(); !s) {
			*error = "OSC " + cfg.osc.host + ":" + std::to_string(cfg.osc.port) + ": " + s.message();
			return false;
		}
		out.add(*out.osc, std::string(cfg.osc.schema == OscOutput::Schema::Vmc ? "osc-vmc " : "osc ") +
					  cfg.osc.host + ":" + std::to_string(cfg.osc.port));
	}
	return true;
}

// When a run ends: the end of the stream, opts.frames processed, opts.stop,
// or -- so a dead trigger cannot hold a bounded run -- the trigger lost
// (LoopConfig::triggerLossNs without an edge) once the run's N trigger
// periods of rig time have passed.
struct RunLimit {
	const RunOptions &opts;
	uint64_t frames = 0;
	int64_t periodNs = 0, rigStartNs = 0;
	bool reached(const FrameLoop &loop) const
	{
		if (opts.stop && opts.stop->load())
			return true;
		if (frames == 0)
			return false;
		return loop.framesDone() >= frames ||
		       (loop.triggerLost() && loop.clock().nowNs() - rigStartNs >= int64_t(frames) * periodNs);
	}
};

// Synchronous: one frame at a time (boards on a virtual clock: the runs are
// deterministic).
void runSynchronous(FrameLoop &loop, const RunLimit &limit, Supervisor &sup, TrackingPipeline &pipeline,
		    hal::Clock &perf)
{
	while (!limit.reached(loop)) {
		if (loop.runOnce().code() == -ENODATA)
			break; // end of the recording
		sup.tick(perf.nowNs(), loop, pipeline);
	}
}

// Threaded (boards on CLOCK_MONOTONIC): LoopRunner, checked every 20 ms.
Status runThreaded(FrameLoop &loop, LoopRunner &runner, hal::Trigger &trigger, hal::Clock &perf, const RunLimit &limit,
		   const RealtimeSettings &rt, RealtimeReport &rtReport, RunnerCounters &out, Supervisor &sup,
		   TrackingPipeline &pipeline)
{
	if (rt.enabled)
		applyProcessRealtime(rt, rtReport);
	if (Status s = runner.start(loop, trigger, &rt, &rtReport); !s)
		return s;
	while (!limit.reached(loop)) {
		perf.sleepUntilNs(perf.nowNs() + 20'000'000);
		sup.tick(perf.nowNs(), loop, pipeline);
	}
	runner.stop();
	out = runner.counters();
	return Status::ok();
}

void fillReport(const FrameLoop &loop, const TrackingPipeline &pipeline, const Outputs &outs, const BoardIo &io,
		const RunnerCounters &rc, RunReport &rep)
{
	const LoopCounters &c = loop.counters();
	rep.frames = c.frames;
	rep.sets = c.sets;
	rep.droppedSets = c.droppedSets;
	rep.deadlineMisses = c.deadlineMisses;
	rep.edgeTimeouts = c.edgeTimeouts;
	rep.triggerErrors = c.triggerErrors + rc.triggerErrors;
	rep.triggerOutages = c.triggerOutages;
	rep.longestOutageS = double(c.longestOutageNs) * 1e-9;
	rep.partialSets = c.partialSets;
	rep.processErrors = c.processErrors;
	rep.skippedSlots = io.trigger->skippedSlots();
	rep.edgeOverruns = rc.edgeOverruns;
	// Threaded: every edge the trigger thread saw; else the acquired sets'.
	rep.triggerRateHz = io.threaded ? rc.triggerRateHz()
					: (c.sets > 1 && c.lastEdgeNs > c.firstEdgeNs
						   ? double(c.sets - 1) * 1e9 / double(c.lastEdgeNs - c.firstEdgeNs)
						   : 0.0);
	rep.threaded = io.threaded;
	for (int i = 0; i < io.cameraCount; ++i)
		rep.droppedFrames += loop.frameSetStats().missing[size_t(i)];
	rep.lostFrames = pipeline.counters().lostFrames;
	rep.reinitialisations = pipeline.counters().reinitialisations;
	rep.reacquisitions = pipeline.counters().reacquisitions;
	rep.headingFlips = pipeline.counters().headingFlips;
	rep.backgroundRelearns = pipeline.counters().backgroundRelearns;
	for (int i = 0; i < outs.count; ++i) {
		SinkSummary s;
		s.name = outs.names[size_t(i)];
		s.published = outs.counting[size_t(i)].published;
		s.errors = outs.counting[size_t(i)].errors;
		const hal::PoseSink *inner = outs.counting[size_t(i)].inner;
		if (inner == outs.candump.get())
			s.dropped = outs.candump->droppedPoses();
		else if (inner == outs.can.get())
			s.dropped = outs.can->stats().framesDropped;
		else if (inner == outs.osc.get())
			s.dropped = outs.osc->stats().dropped;
		rep.poses = std::max(rep.poses, s.published);
		rep.trackedPoses = std::max(rep.trackedPoses, outs.counting[size_t(i)].tracked);
		rep.sinks.push_back(s);
	}
	for (size_t i = 0; i < size_t(Series::Count); ++i) {
		StageSummary st;
		st.name = seriesName(Series(i));
		std::vector<int64_t> v = loop.samples(Series(i));
		summarise(v, st);
		// Median and p99 are of the latest samples; the count and the
		// maximum are of the whole run (a burst an hour ago stays visible).
		st.count = loop.sampleTotal(Series(i));
		st.maxMs = double(loop.sampleMax(Series(i))) * 1e-6;
		rep.stages.push_back(st);
	}
	for (int i = 0; i < io.cameraCount; ++i)
		rep.cameras.push_back(io.cameraNames[size_t(i)]);
}

} // namespace

bool runFirmware(const FirmwareConfig &cfg, const common::Rig &rig, const RunOptions &opts, BoardIo &io, RunReport &rep,
		 std::string *error)
{
	rep.deadlineMs = cfg.tracker.deadlineMs;
	std::unique_ptr<TrackerBundle> bundle;
	TrackingPipeline pipeline;
	ModelTrial trial;
	if (!startModel(cfg, rig, opts, bundle, pipeline, *io.perfClock, trial, rep, error))
		return false;
	for (const std::string &n : rep.modelNotes)
		PLOG(Image, Warn, "model: %s", n.c_str());
	Outputs outs;
	if (!buildOutputs(cfg, *io.clock, io, outs, error))
		return false;
	if (opts.observer)
		outs.add(*opts.observer, std::string("observer ") + opts.observer->name());

	LoopConfig lc = io.loop;
	lc.frameBudgetNs = int64_t(cfg.tracker.deadlineMs * 1e6); // the one deadline
	LoopRunner runner;
	FrameLoop loop;
	hal::Trigger &loopTrigger = io.threaded ? runner.edgeSource() : *io.trigger;
	if (Status s = loop.init(loopTrigger, io.cameras.data(), io.cameraCount, *io.clock, *io.perfClock, pipeline,
				 outs.sinks.data(), outs.count, lc);
	    !s) {
		*error = std::string("frame loop: ") + s.message();
		return false;
	}
	// Paced output on the virtual-clock boards: poses leave at the real time
	// of their trigger edge; a stall of more than two periods restarts the
	// schedule instead of bursting (pacer.h).
	hal::MonotonicClock realClock;
	Pacer pacer;
	rep.paced = opts.paced && !io.threaded;
	if (rep.paced) {
		const int64_t period = int64_t(1'000'000'000ull * cfg.trigger.rateDen / cfg.trigger.rateNum);
		if (Status s = pacer.init(realClock, 2 * period); !s) {
			*error = std::string("pacer: ") + s.message();
			return false;
		}
		loop.setPacer(&pacer);
	}
	RunLimit limit{ opts };
	limit.frames = opts.frames ? opts.frames : io.streamFrames;
	limit.periodNs = int64_t(1'000'000'000ull * cfg.trigger.rateDen / cfg.trigger.rateNum);
	limit.rigStartNs = io.clock->nowNs();
	RunnerCounters rc;
	RealtimeReport rtReport;
	const int64_t t0 = io.perfClock->nowNs();
	Supervisor sup;
	if (!sup.init(cfg, t0, io.cameraNames.data(), io.cameraCount, outs.can.get(), outs.candump.get(),
		      rep.slotLetter, rep.signatureChecked, error))
		return false;
	sup.watchDevices(io.retrying.data(), io.cameraCount, io.triggerState);
	sup.watchModel(&trial, rep.modelState);
	const model::ImageInfo &image = bundle->loaded.view().info();
	sup.modelImage(image.schemaVersion, image.imageSha256.data(), image.createdUnixSeconds);
	sup.sendOsc(outs.osc.get());
	sup.relearnFlag(opts.relearn);
	pipeline.setAutoRelearn(uint64_t(cfg.tracker.relearnEmptyS * rig.frameRateHz + 0.5));
	sup.onStatus(opts.onStatus);
	// What is missing is reconnected by the retrier's thread, never the loop's.
	RetryPolicy rp;
	rp.initialNs = int64_t(cfg.devices.retryInitialMs) * 1'000'000;
	rp.maxNs = int64_t(cfg.devices.retryMaxMs) * 1'000'000;
	DeviceRetrier retrier(rp);
	for (int i = 0; i < io.cameraCount; ++i)
		if (io.retrying[size_t(i)])
			(void)retrier.addCamera(*io.retrying[size_t(i)]);
	if (outs.can && io.retryDevices)
		(void)retrier.addCan(*outs.can, "CAN interface " + cfg.can.interface);
	if (io.retryDevices)
		retrier.start();
	if (io.threaded) {
		if (Status s = runThreaded(loop, runner, *io.trigger, *io.perfClock, limit, cfg.realtime, rtReport, rc,
					   sup, pipeline);
		    !s) {
			retrier.stop();
			sup.stop();
			*error = std::string("loop runner: ") + s.message();
			return false;
		}
	} else
		runSynchronous(loop, limit, sup, pipeline, *io.perfClock);
	retrier.stop();
	sup.stop();
	trial.end();
	rep.modelState = trial.state() == ModelTrial::State::Confirmed ? uint8_t(0) : rep.modelState;
	rep.trialConfirmed = trial.state() == ModelTrial::State::Confirmed;
	for (int i = 0; i < io.cameraCount; ++i)
		if (io.retrying[size_t(i)]) {
			rep.cameraLosses += io.retrying[size_t(i)]->losses();
			rep.cameraReconnects += io.retrying[size_t(i)]->reconnects();
		}
	rep.statusRecords = sup.statusRecords();
	rep.wallSeconds = double(io.perfClock->nowNs() - t0) * 1e-9;
	fillReport(loop, pipeline, outs, io, rc, rep);
	rep.pacer = pacer.stats();
	rep.realtime = rtReport.steps();
	return true;
}

std::string formatReport(const RunReport &r)
{
	std::string o;
	char b[512];
	snprintf(b, sizeof(b), "board %s, model %s%s%s, tracker %s (%d particles)\n", r.board.c_str(), r.model.c_str(),
		 r.signatureChecked ? " (signature ok)" : " (unsigned/unchecked)",
		 r.modelSlot.empty() ? "" : (", " + r.modelSlot).c_str(), r.tracker.c_str(), r.particles);
	o += b;
	for (const std::string &n : r.modelNotes)
		o += "model: " + n + "\n";
	if (r.modelState == 1 || r.trialConfirmed)
		o += r.trialConfirmed ? "model: trial confirmed\n" : "model: on trial, not yet confirmed\n";
	o += "cameras:";
	for (const std::string &c : r.cameras)
		o += " " + c;
	o += "\n";
	snprintf(b, sizeof(b),
		 "frames %llu, poses %llu (%llu tracking), partial sets %llu, dropped camera frames %llu, "
		 "edge timeouts %llu, process errors %llu\n",
		 (unsigned long long)r.frames, (unsigned long long)r.poses, (unsigned long long)r.trackedPoses,
		 (unsigned long long)r.partialSets, (unsigned long long)r.droppedFrames,
		 (unsigned long long)r.edgeTimeouts, (unsigned long long)r.processErrors);
	o += b;
	snprintf(b, sizeof(b),
		 "%s: trigger %.2f Hz, sets %llu, processed %llu, dropped %llu (oldest waiting set, queue full), "
		 "skipped trigger slots %llu, edge overruns %llu\n",
		 r.threaded ? "threaded" : "synchronous", r.triggerRateHz, (unsigned long long)r.sets,
		 (unsigned long long)r.frames, (unsigned long long)r.droppedSets, (unsigned long long)r.skippedSlots,
		 (unsigned long long)r.edgeOverruns);
	o += b;
	snprintf(b, sizeof(b), "status records %llu (1 Hz: STATUS=, MQTT, CAN PIR_STATUS, OSC)\n",
		 (unsigned long long)r.statusRecords);
	o += b;
	if (r.backgroundRelearns) {
		snprintf(b, sizeof(b), "background re-learnt %llu times (command, SIGUSR1 or empty scene)\n",
			 (unsigned long long)r.backgroundRelearns);
		o += b;
	}
	if (r.cameraLosses || r.cameraReconnects) {
		snprintf(b, sizeof(b), "cameras lost mid-run %llu, reconnected %llu\n",
			 (unsigned long long)r.cameraLosses, (unsigned long long)r.cameraReconnects);
		o += b;
	}
	for (const RealtimeStep &st : r.realtime) {
		snprintf(b, sizeof(b), "realtime %s%s: %s\n", st.ok ? "" : "WARNING ", st.what.c_str(),
			 st.detail.c_str());
		o += b;
	}
	if (r.paced) {
		snprintf(b, sizeof(b),
			 "paced (--realtime): mean output period %.3f ms, waited %llu, late %llu (worst %.1f ms), "
			 "schedule restarts %llu\n",
			 r.pacer.meanPeriodNs() * 1e-6, (unsigned long long)r.pacer.waited,
			 (unsigned long long)r.pacer.late, double(r.pacer.maxLateNs) * 1e-6,
			 (unsigned long long)r.pacer.reanchors);
		o += b;
	}
	snprintf(b, sizeof(b), "trigger outages %llu (longest %.1f s without an edge), trigger errors %llu\n",
		 (unsigned long long)r.triggerOutages, r.longestOutageS, (unsigned long long)r.triggerErrors);
	o += b;
	snprintf(b, sizeof(b),
		 "deadline misses %llu (> %.1f ms), lost frames %llu, re-initialisations %llu, re-acquired %llu, "
		 "turned front/back %llu\n",
		 (unsigned long long)r.deadlineMisses, r.deadlineMs, (unsigned long long)r.lostFrames,
		 (unsigned long long)r.reinitialisations, (unsigned long long)r.reacquisitions,
		 (unsigned long long)r.headingFlips);
	o += b;
	for (const SinkSummary &s : r.sinks) {
		snprintf(b, sizeof(b), "sink %-28s poses %llu, errors %llu, dropped %llu\n", s.name.c_str(),
			 (unsigned long long)s.published, (unsigned long long)s.errors, (unsigned long long)s.dropped);
		o += b;
	}
	o += "stage       count   median ms   p99 ms   max ms\n";
	for (const StageSummary &s : r.stages) {
		snprintf(b, sizeof(b), "%-10s %6llu %11.3f %8.3f %8.3f\n", s.name, (unsigned long long)s.count,
			 s.medianMs, s.p99Ms, s.maxMs);
		o += b;
	}
	snprintf(b, sizeof(b), "wall %.2f s\n", r.wallSeconds);
	o += b;
	return o;
}

} // namespace pirouette::firmware
