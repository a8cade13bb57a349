// SPDX-License-Identifier: Apache-2.0
#include "roots/board.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "pirouette/image/image.h"
#include "pirouette/image/slots.h"
#include "pirouette/model/model.h"
#include "pirouette/socketcan/can_io.h"
#include "pirouette/socketcan/sinks.h"
#include "pirouette/udp/osc_sink.h"
#include "pirouette/udp/udp_io.h"

#include "loop_pipeline.h"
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

} // namespace

bool runFirmware(const FirmwareConfig &cfg, const common::Rig &rig, const RunOptions &opts, BoardIo &io, RunReport &rep,
		 std::string *error)
{
	rep.deadlineMs = cfg.tracker.deadlineMs;

	// ---- model image ----
	uint8_t key[image::kPublicKeySize];
	model::LoadOptions lo;
	if (!cfg.tracker.publicKey.empty()) {
		if (!readPublicKey(cfg.tracker.publicKey, key, error))
			return false;
		lo.publicKey = key;
	}
	// Loaded (and checked) once, straight into the bundle that tracks it.
	std::string modelPath = !opts.modelPath.empty() ? opts.modelPath : cfg.tracker.model;
	TrackerBundle bundle;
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

	TrackerOptions to;
	to.particles = cfg.tracker.particles;
	to.seed = cfg.tracker.seed;
	if (Status s = bundle.buildLoaded(float(rig.frameRateHz), to, error); !s)
		return false;
	rep.tracker = bundle.tracker->name();
	rep.particles = bundle.tracker->particleCount();

	TrackingPipeline pipeline;
	if (Status s = pipeline.init(rig, bundle.body, bundle.blobShapes(), *bundle.tracker, *io.perfClock); !s) {
		*error = std::string("tracking pipeline: ") + s.message();
		return false;
	}

	// ---- outputs ----
	hal::Clock &clock = *io.clock;
	socketcan::SystemCanIo canIo;
	udp::SystemUdpIo udpIo;
	std::unique_ptr<socketcan::CandumpSink> candump;
	std::unique_ptr<socketcan::SocketCanSink> can;
	std::unique_ptr<udp::OscSink> osc;
	std::array<CountingSink, kMaxSinks> counting{};
	std::array<hal::PoseSink *, kMaxSinks> sinks{};
	int nSinks = 0;
	std::vector<std::string> sinkNames;
	if (cfg.can.enabled && cfg.can.mode == CanOutput::Mode::Candump) {
		candump = std::make_unique<socketcan::CandumpSink>(clock, cfg.can.interface.c_str());
		if (Status s = candump->open(cfg.can.logPath.c_str()); !s) {
			*error = "candump log " + cfg.can.logPath + ": " + s.message();
			return false;
		}
		counting[size_t(nSinks)].inner = candump.get();
		sinkNames.push_back("candump " + cfg.can.logPath);
		nSinks++;
	}
	if (cfg.can.enabled && cfg.can.mode == CanOutput::Mode::SocketCan) {
		socketcan::CanSinkOptions co;
		snprintf(co.interface, sizeof(co.interface), "%s", cfg.can.interface.c_str());
		can = std::make_unique<socketcan::SocketCanSink>(canIo, clock, co);
		if (Status s = can->open(); !s) {
			*error = "CAN interface " + cfg.can.interface + ": " + s.message() +
				 " (bring it up with `ip link set " + cfg.can.interface + " up type can bitrate " +
				 std::to_string(cfg.can.bitrate) + "`)";
			return false;
		}
		counting[size_t(nSinks)].inner = can.get();
		sinkNames.push_back("socketcan " + cfg.can.interface);
		nSinks++;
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
		osc = std::make_unique<udp::OscSink>(udpIo, clock, oo);
		if (Status s = osc->open(); !s) {
			*error = "OSC " + cfg.osc.host + ":" + std::to_string(cfg.osc.port) + ": " + s.message();
			return false;
		}
		counting[size_t(nSinks)].inner = osc.get();
		sinkNames.push_back(std::string(cfg.osc.schema == OscOutput::Schema::Vmc ? "osc-vmc " : "osc ") +
				    cfg.osc.host + ":" + std::to_string(cfg.osc.port));
		nSinks++;
	}
	for (int i = 0; i < nSinks; ++i)
		sinks[size_t(i)] = &counting[size_t(i)];

	// ---- loop ----
	FrameLoop loop;
	if (Status s = loop.init(*io.trigger, io.cameras.data(), io.cameraCount, clock, *io.perfClock, pipeline,
				 sinks.data(), nSinks, io.loop);
	    !s) {
		*error = std::string("frame loop: ") + s.message();
		return false;
	}
	const uint64_t frames = opts.frames ? opts.frames : io.streamFrames;
	// Per-frame samples for median/p99, preallocated (a ring once full).
	constexpr size_t kSamples = 1u << 16;
	const size_t nStages = size_t(Stage::Count) + 1;
	std::vector<std::vector<int64_t>> samples(nStages);
	for (auto &v : samples)
		v.reserve(frames ? std::min<size_t>(frames, kSamples) : kSamples);
	std::array<size_t, size_t(Stage::Count) + 1> cursor{};
	auto record = [&](size_t i, int64_t ns) {
		if (samples[i].size() < kSamples)
			samples[i].push_back(ns);
		else
			samples[i][cursor[i]++ % kSamples] = ns;
	};
	const int64_t deadlineNs = int64_t(cfg.tracker.deadlineMs * 1e6);
	const int64_t t0 = io.perfClock->nowNs();
	// A dead trigger cannot hold a bounded run: once the trigger is lost
	// (LoopConfig::triggerLossNs without an edge) and the run's N trigger
	// periods of rig time have passed, it ends with what it processed.
	const int64_t periodNs = int64_t(1'000'000'000ull * cfg.trigger.rateDen / cfg.trigger.rateNum);
	const int64_t rigStart = clock.nowNs();
	auto slotsOver = [&] {
		return frames != 0 && loop.triggerLost() && clock.nowNs() - rigStart >= int64_t(frames) * periodNs;
	};
	while (!(opts.stop && opts.stop->load()) && (frames == 0 || loop.counters().frames < frames) && !slotsOver()) {
		std::array<uint64_t, size_t(Stage::Count) + 1> before{};
		for (size_t i = 0; i < size_t(Stage::Count); ++i)
			before[i] = loop.counters().stage[i].count;
		before[size_t(Stage::Count)] = loop.counters().frame.count;
		const Status s = loop.runOnce();
		if (s.code() == -ENODATA)
			break; // end of the recording
		const LoopCounters &c = loop.counters();
		for (size_t i = 0; i < size_t(Stage::Count); ++i)
			if (c.stage[i].count != before[i])
				record(i, c.stage[i].lastNs);
		if (c.frame.count != before[size_t(Stage::Count)]) {
			record(size_t(Stage::Count), c.frame.lastNs);
			if (c.frame.lastNs > deadlineNs)
				rep.deadlineMisses++;
		}
	}
	rep.wallSeconds = double(io.perfClock->nowNs() - t0) * 1e-9;

	const LoopCounters &c = loop.counters();
	rep.frames = c.frames;
	rep.edgeTimeouts = c.edgeTimeouts;
	rep.triggerErrors = c.triggerErrors;
	rep.triggerOutages = c.triggerOutages;
	rep.longestOutageS = double(c.longestOutageNs) * 1e-9;
	rep.partialSets = c.partialSets;
	rep.processErrors = c.processErrors;
	for (int i = 0; i < io.cameraCount; ++i)
		rep.droppedFrames += loop.frameSetStats().missing[size_t(i)];
	rep.lostFrames = pipeline.counters().lostFrames;
	rep.reinitialisations = pipeline.counters().reinitialisations;
	rep.reacquisitions = pipeline.counters().reacquisitions;
	rep.headingFlips = pipeline.counters().headingFlips;
	for (int i = 0; i < nSinks; ++i) {
		SinkSummary s;
		s.name = sinkNames[size_t(i)];
		s.published = counting[size_t(i)].published;
		s.errors = counting[size_t(i)].errors;
		rep.poses = std::max(rep.poses, s.published);
		rep.trackedPoses = std::max(rep.trackedPoses, counting[size_t(i)].tracked);
		rep.sinks.push_back(s);
	}
	if (candump)
		for (SinkSummary &s : rep.sinks)
			if (s.name.rfind("candump", 0) == 0)
				s.dropped = candump->droppedPoses();
	if (can)
		for (SinkSummary &s : rep.sinks)
			if (s.name.rfind("socketcan", 0) == 0)
				s.dropped = can->stats().framesDropped;
	if (osc)
		for (SinkSummary &s : rep.sinks)
			if (s.name.rfind("osc", 0) == 0)
				s.dropped = osc->stats().dropped;
	for (size_t i = 0; i < nStages; ++i) {
		StageSummary st;
		st.name = i < size_t(Stage::Count) ? kStageBudgets[i].name : "frame";
		summarise(samples[i], st);
		rep.stages.push_back(st);
	}
	for (int i = 0; i < io.cameraCount; ++i)
		rep.cameras.push_back(io.cameraNames[size_t(i)]);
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
	o += "stage      count   median ms   p99 ms   max ms\n";
	for (const StageSummary &s : r.stages) {
		snprintf(b, sizeof(b), "%-9s %6llu %11.3f %8.3f %8.3f\n", s.name, (unsigned long long)s.count,
			 s.medianMs, s.p99Ms, s.maxMs);
		o += b;
	}
	snprintf(b, sizeof(b), "wall %.2f s\n", r.wallSeconds);
	o += b;
	return o;
}

} // namespace pirouette::firmware
