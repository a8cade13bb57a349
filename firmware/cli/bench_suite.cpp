// SPDX-License-Identifier: Apache-2.0
// `pirouette bench suite CONFIG`: the accuracy suite (docs/results.md).
//
// Leave-one-take-out over every take (clip) of a training config: a model is
// trained without the take (all of it), segments of the held-out take are
// rendered starting at seed-chosen offsets, at a seed-chosen root position
// and heading in the capture volume and with a seed-chosen appearance, on
// each rig, and tracked by each tracker. Nothing in it is chosen on the
// numbers it reports: the seeds pick the segments, placements and
// appearances; --seed-base picks other ones.
//
// Per run: the 15-joint error, frames > 150 mm, heading error (hip axis yaw,
// estimate vs truth), frames reversed (> 90 degrees) and the longest reversed
// run, lost frames, re-acquisition after a forced loss, CPU per frame,
// the error budget (cli/error_budget.h: evidence floor, model floor) and the
// frames flagged out of model (on these takes: false alarms). With
// --ood-clip: a clip outside the config's motion, tracked on the model of
// every take, scored separately on its labelled out-of-model frames, with
// the precision, recall and frames to flag of the tracker's kPoseOutOfModel
// flag.
//
// Cached in --out: models/without-<take>/ (keyed by the training inputs'
// SHA-256) and rec/<take>-<rig>-s<seed>/ (keyed by every render setting), so
// a rerun only tracks. Writes OUT/suite.md, OUT/suite.json, OUT/runs.csv.

#include "cli/bench_suite.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "pirouette/common/log.h"
#include "pirouette/learn/pipeline.h"

#include "cli/args.h"
#include "cli/error_budget.h"
#include "cli/sim_render.h"
#include "loop_replay.h"

namespace fs = std::filesystem;

namespace pirouette::cli {

namespace {

double threadCpuSeconds()
{
	timespec ts{};
	clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
	return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double processCpuSeconds()
{
	timespec ts{};
	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
	return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

uint64_t mix(uint64_t x)
{
	x += 0x9E3779B97F4A7C15ull;
	x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
	x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
	return x ^ (x >> 31);
}

uint64_t hashString(const std::string &s)
{
	uint64_t h = 1469598103934665603ull;
	for (unsigned char c : s)
		h = (h ^ c) * 1099511628211ull;
	return h;
}

std::string hex(const std::array<uint8_t, 32> &h)
{
	static const char *d = "0123456789abcdef";
	std::string s;
	for (uint8_t b : h) {
		s += d[b >> 4];
		s += d[b & 15];
	}
	return s;
}

std::string readFile(const std::string &p)
{
	std::ifstream f(p);
	std::stringstream ss;
	ss << f.rdbuf();
	return ss.str();
}

void writeFile(const std::string &p, const std::string &text)
{
	const std::string tmp = p + ".tmp";
	{
		std::ofstream f(tmp);
		f << text;
	}
	fs::rename(tmp, p);
}

std::string takeName(const learn::ClipSpec &c) { return fs::path(c.motion).stem().string(); }

struct Settings {
	std::string config, out;
	int seeds = 10;
	uint64_t seedBase = 0;
	std::vector<std::string> rigs = { "sim4", "sim5" };
	std::vector<std::string> trackers = { "ours", "fomm", "pose-vlmm", "apf", "latent-apf" };
	std::vector<std::string> takes; // empty: all
	int particles = 500;
	std::vector<std::pair<std::string, float>> params; // --param NAME=V, every tracker
	int segmentFrames = 90;
	int backgroundFrames = 25;
	bool forceLoss = true;
	bool appearance = true;
	bool budget = true;
	bool quick = false;
	bool verbose = false;
	bool oodOnly = false;
	std::vector<std::string> oodClip; // {asf, amc}
	std::vector<std::pair<int, int>> oodFrames;
	std::string rigDir;
};

struct Run {
	std::string take, rig, tracker;
	int seed = 0;
	uint64_t start = 0;
	double placeX = 0, placeZ = 0, placeYawDeg = 0;
	int frames = 0, gtFrames = 0;
	double mean = 0, median = 0, share150 = 0;
	int lost = 0, reacq = -2; // -2: no forced loss, -1: never
	double headingDeg = 0;
	int reversed = 0, longestReversed = 0;
	double evidenceFloor = -1, modelFloor = -1;
	double cpuMsPerFrame = 0, pipelineMs = 0, fps = 0;
	std::array<double, body::kNumEvalJoints> joint{};
	// Out-of-model runs: error on the labelled frames / the others, flag counts.
	bool ood = false;
	double meanIn = 0, meanOut = 0;
	int recallHit = 0, recallTotal = 0, flagged = 0, flaggedRight = 0;
	// Every run: frames flagged out of model (on a held-out take of the
	// config's own motion: false alarms). Out-of-model runs: labelled runs
	// (onsets) and, of those flagged, the frames from the onset to the flag.
	int onsets = 0, onsetsFlagged = 0;
	double onsetDelaySum = 0;
};

struct Stat {
	std::vector<double> v;
	void add(double x)
	{
		if (std::isfinite(x))
			v.push_back(x);
	}
	double mean() const
	{
		double s = 0;
		for (double x : v)
			s += x;
		return v.empty() ? NAN : s / double(v.size());
	}
	double sd() const
	{
		if (v.size() < 2)
			return 0;
		const double m = mean();
		double s = 0;
		for (double x : v)
			s += (x - m) * (x - m);
		return std::sqrt(s / double(v.size() - 1));
	}
	double max() const { return v.empty() ? NAN : *std::max_element(v.begin(), v.end()); }
};

// Trains (or reuses) the model of `cfg` into dir; returns the model path.
std::string trainCached(const learn::TrainConfig &cfg, const std::string &dir, FILE *log)
{
	const std::string stamp = hex(learn::sourceHash(cfg)) + " " + std::to_string(cfg.clips.size()) + "\n";
	const std::string model = dir + "/model.bin";
	if (fs::exists(model) && readFile(dir + "/suite-stamp.txt") == stamp) {
		fprintf(log, "  model %s: cached\n", model.c_str());
		return model;
	}
	fs::create_directories(dir);
	std::ofstream trainLog(dir + "/train.log");
	const double c0 = processCpuSeconds();
	const learn::TrainReport rep = learn::runTraining(cfg, dir, trainLog);
	fprintf(log, "  model %s: trained, %d prototypes, %d VLMM states, %.1f s CPU\n", model.c_str(), rep.prototypes,
		rep.vlmmStates, processCpuSeconds() - c0);
	writeFile(dir + "/suite-stamp.txt", stamp);
	return model;
}

// Renders (or reuses) one recording.
void renderCached(const RenderJob &job, const std::string &appearanceKey, FILE *log)
{
	std::ostringstream st;
	st << "v2 " << PIROUETTE_VERSION << "\n";
	for (const std::string &c : job.clip)
		st << c << "\n";
	st << job.rigPath << " seed " << job.seed << " bg " << job.bgFrames << " start " << job.motion.start
	   << " frames " << job.motion.frames << " place " << job.motion.place << " " << job.motion.placeXMm << " "
	   << job.motion.placeZMm << " " << job.motion.placeYawRad << " appearance " << appearanceKey << "\n";
	const std::string stamp = st.str();
	if (fs::exists(job.out + "/frames.csv") && readFile(job.out + "/suite-stamp.txt") == stamp)
		return;
	RenderJob j = job;
	j.force = true;
	RenderResult r;
	renderRecording(j, r);
	writeFile(job.out + "/suite-stamp.txt", stamp);
	fprintf(log, "  rendered %s: %llu motion frames from frame %llu, %.1f s\n", job.out.c_str(),
		(unsigned long long)r.motionFrames, (unsigned long long)r.startFrame, r.seconds);
}

double cachedNumber(const std::string &path, const std::function<double()> &compute)
{
	if (fs::exists(path)) {
		const std::string t = readFile(path);
		if (!t.empty())
			return std::strtod(t.c_str(), nullptr);
	}
	const double v = compute();
	char b[64];
	snprintf(b, sizeof(b), "%.4f\n", v);
	writeFile(path, b);
	return v;
}

// One tracking run on a recording; fills the tracker part of `run`.
bool track(const Settings &s, const std::string &recording, const std::string &model, Run &run,
	   const std::vector<uint64_t> &forceLoss, const std::vector<bool> *oodLabel, std::string *error)
{
	TrackRunOptions o;
	o.recordingDir = recording;
	o.modelPath = model;
	if (!firmware::parseTrackerKind(run.tracker.c_str(), o.tracker.kind)) {
		*error = "unknown tracker " + run.tracker;
		return false;
	}
	o.tracker.particles = s.particles;
	o.tracker.params = s.params;
	o.tracker.seed = uint64_t(run.seed);
	o.forceLossFrames = forceLoss;
	TrackRunResult res;
	const double c0 = threadCpuSeconds();
	if (!runTrackOnRecording(o, res, error))
		return false;
	const double cpu = threadCpuSeconds() - c0;
	run.frames = int(res.frames.size());
	run.gtFrames = res.gtFrames;
	run.mean = res.trackedGtFrames ? res.meanErrorMm : NAN;
	run.median = res.trackedGtFrames ? res.medianErrorMm : NAN;
	run.share150 = res.shareOver150;
	run.lost = res.lostFrames;
	run.reacq = res.reacquisitionFrames.empty() ? -2 : res.reacquisitionFrames[0];
	run.headingDeg = res.headingMeanDeg;
	run.reversed = res.reversedFrames;
	run.longestReversed = res.longestReversedRun;
	run.cpuMsPerFrame = res.loop.frames ? 1e3 * cpu / double(res.loop.frames) : 0;
	const auto &st = res.loop.stage;
	run.pipelineMs =
		1e-6 * (st[size_t(firmware::Stage::Predict)].meanNs() + st[size_t(firmware::Stage::Evidence)].meanNs() +
			st[size_t(firmware::Stage::Update)].meanNs());
	run.fps = res.wallSeconds > 0 ? double(res.loop.frames) / res.wallSeconds : 0;
	std::array<double, body::kNumEvalJoints> js{};
	int n = 0;
	Stat in, out;
	const int bg = [&] {
		int b = 0;
		replay::Recording rec;
		if (rec.open(recording))
			b = rec.backgroundFrames();
		return b;
	}();
	for (const TrackedFrame &t : res.frames) {
		if (!t.hasGroundTruth)
			continue;
		const int k = int(t.frame) - bg; // motion frame
		const bool label = oodLabel && k >= 0 && k < int(oodLabel->size()) && (*oodLabel)[size_t(k)];
		if (oodLabel) {
			// Recall over the labelled frames at least 15 frames into their
			// labelled run (the flag may take 15 frames); precision: a flag
			// is right on a labelled frame or within 15 frames after one.
			int since = 0;
			while (label && since < 15 && k - since - 1 >= 0 && (*oodLabel)[size_t(k - since - 1)])
				since++;
			bool after = label;
			for (int d = 1; d <= 15 && !after; ++d)
				after = k - d >= 0 && k - d < int(oodLabel->size()) && (*oodLabel)[size_t(k - d)];
			if (label && since >= 15) {
				run.recallTotal++;
				run.recallHit += t.outOfModel ? 1 : 0;
			}
			if (t.outOfModel) {
				run.flagged++;
				run.flaggedRight += after ? 1 : 0;
			}
		} else if (t.outOfModel) {
			run.flagged++;
		}
		if (!t.tracked)
			continue;
		if (oodLabel)
			(label ? out : in).add(t.meanErrorMm);
		for (int j = 0; j < body::kNumEvalJoints; ++j) {
			double d2 = 0;
			for (int c = 0; c < 3; ++c) {
				const double d =
					double(t.joints[size_t(j)][size_t(c)]) - t.gt.joints[size_t(j)][size_t(c)];
				d2 += d * d;
			}
			js[size_t(j)] += std::sqrt(d2);
		}
		n++;
	}
	if (oodLabel) {
		// Frames to flag: from the first frame of each labelled run to the
		// first flagged frame within it (a run never flagged: missed).
		std::vector<int> flagAt(oodLabel->size(), 0);
		for (const TrackedFrame &t : res.frames) {
			const int k = int(t.frame) - bg;
			if (k >= 0 && k < int(flagAt.size()) && t.outOfModel)
				flagAt[size_t(k)] = 1;
		}
		for (int k = 0; k < int(oodLabel->size()); ++k) {
			if (!(*oodLabel)[size_t(k)] || (k > 0 && (*oodLabel)[size_t(k - 1)]))
				continue;
			run.onsets++;
			for (int d = k; d < int(oodLabel->size()) && (*oodLabel)[size_t(d)]; ++d)
				if (flagAt[size_t(d)]) {
					run.onsetsFlagged++;
					run.onsetDelaySum += d - k;
					break;
				}
		}
	}
	for (int j = 0; j < body::kNumEvalJoints; ++j)
		run.joint[size_t(j)] = n ? js[size_t(j)] / n : NAN;
	run.meanIn = in.mean();
	run.meanOut = out.mean();
	return true;
}

std::string fmt(const char *f, double v)
{
	if (!std::isfinite(v))
		return "-";
	char b[64];
	snprintf(b, sizeof(b), f, v);
	return b;
}

std::string pm(const Stat &s) { return fmt("%.1f", s.mean()) + " ± " + fmt("%.1f", s.sd()); }

std::string reacqCell(const std::vector<const Run *> &rs)
{
	Stat got;
	int never = 0, forced = 0;
	for (const Run *r : rs) {
		if (r->reacq == -2)
			continue;
		forced++;
		if (r->reacq < 0)
			never++;
		else
			got.add(r->reacq);
	}
	if (!forced)
		return "-";
	std::string c = fmt("%.1f", got.mean()) + " / " + fmt("%.0f", got.max());
	if (never)
		c += " (" + std::to_string(never) + " of " + std::to_string(forced) + " never)";
	return c;
}

std::string markdown(const Settings &settings, const std::vector<Run> &runs, double cpuTotal)
{
	Settings s = settings;
	for (std::string &r : s.rigs)
		r = fs::path(r).stem().string();
	std::ostringstream m;
	std::vector<int> seedsDone;
	bool anyIn = false;
	for (const Run &r : runs) {
		anyIn = anyIn || !r.ood;
		if (std::find(seedsDone.begin(), seedsDone.end(), r.seed) == seedsDone.end())
			seedsDone.push_back(r.seed);
	}
	m << "Settings: config `" << s.config << "`, " << seedsDone.size() << " of " << s.seeds << " seeds (from "
	  << s.seedBase + 1 << ") done, rigs";
	for (const auto &r : s.rigs)
		m << " " << r;
	m << ", " << s.particles << " particles";
	for (const auto &[name, value] : s.params)
		m << ", " << name << " = " << value;
	if (anyIn)
		m << ", held-out segments of " << s.segmentFrames << " frames after " << s.backgroundFrames
		  << " empty-scene frames" << (s.forceLoss ? ", forced loss at the segment's middle frame" : "");
	m << (s.appearance ? ", appearance per seed" : "") << "; " << runs.size() << " runs, " << fmt("%.0f", cpuTotal)
	  << " s CPU.\n\n";
	if (anyIn) {
		// Summary per rig x tracker.
		m << "### Summary (every held-out take, every seed)\n\n"
		  << "| rig | tracker | runs | mean mm (± sd over runs) | median mm | worst run mm | > 150 mm | heading error ° | "
		     "reversed frames | longest reversed run | lost frames | re-acq. frames mean / max | evidence floor mm | "
		     "model floor mm | CPU ms / frame | evidence + core ms | fps |\n"
		  << "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
		for (const std::string &rig : s.rigs)
			for (const std::string &t : s.trackers) {
				std::vector<const Run *> rs;
				Stat mean, med, share, head, rev, lr, lost, ev, mf, cpu, pipe, fps;
				for (const Run &r : runs)
					if (!r.ood && r.rig == rig && r.tracker == t) {
						rs.push_back(&r);
						mean.add(r.mean);
						med.add(r.median);
						share.add(100.0 * r.share150);
						head.add(r.headingDeg);
						rev.add(r.gtFrames ? 100.0 * r.reversed / r.gtFrames : NAN);
						lr.add(r.longestReversed);
						lost.add(r.lost);
						ev.add(r.evidenceFloor >= 0 ? r.evidenceFloor : NAN);
						mf.add(r.modelFloor >= 0 ? r.modelFloor : NAN);
						cpu.add(r.cpuMsPerFrame);
						pipe.add(r.pipelineMs);
						fps.add(r.fps);
					}
				if (rs.empty())
					continue;
				m << "| " << rig << " | " << t << " | " << rs.size() << " | " << pm(mean) << " | "
				  << fmt("%.1f", med.mean()) << " | " << fmt("%.1f", mean.max()) << " | "
				  << fmt("%.1f%%", share.mean()) << " | " << fmt("%.1f", head.mean()) << " | "
				  << fmt("%.1f%%", rev.mean()) << " | " << fmt("%.0f", lr.max()) << " | "
				  << fmt("%.1f", lost.mean()) << " | " << reacqCell(rs) << " | "
				  << fmt("%.1f", ev.mean()) << " | " << fmt("%.1f", mf.mean()) << " | "
				  << fmt("%.1f", cpu.mean()) << " | " << fmt("%.2f", pipe.mean()) << " | "
				  << fmt("%.1f", fps.mean()) << " |\n";
			}
		// Per take.
		std::vector<std::string> takes;
		for (const Run &r : runs)
			if (!r.ood && std::find(takes.begin(), takes.end(), r.take) == takes.end())
				takes.push_back(r.take);
		m << "\n### Per held-out take\n\n"
		  << "| take | rig | tracker | runs | mean mm (± sd) | worst run mm | > 150 mm | heading error ° | longest "
		     "reversed run | evidence floor mm | model floor mm |\n"
		  << "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
		for (const std::string &tk : takes)
			for (const std::string &rig : s.rigs)
				for (const std::string &t : s.trackers) {
					Stat mean, share, head, lr, ev, mf;
					int n = 0;
					for (const Run &r : runs)
						if (!r.ood && r.take == tk && r.rig == rig && r.tracker == t) {
							n++;
							mean.add(r.mean);
							share.add(100.0 * r.share150);
							head.add(r.headingDeg);
							lr.add(r.longestReversed);
							ev.add(r.evidenceFloor >= 0 ? r.evidenceFloor : NAN);
							mf.add(r.modelFloor >= 0 ? r.modelFloor : NAN);
						}
					if (!n)
						continue;
					m << "| " << tk << " | " << rig << " | " << t << " | " << n << " | " << pm(mean)
					  << " | " << fmt("%.1f", mean.max()) << " | " << fmt("%.1f%%", share.mean())
					  << " | " << fmt("%.1f", head.mean()) << " | " << fmt("%.0f", lr.max())
					  << " | " << fmt("%.1f", ev.mean()) << " | " << fmt("%.1f", mf.mean())
					  << " |\n";
				}
		// Per joint.
		m << "\n### Per joint (mean 3-D error mm over tracked frames, every take and seed)\n\n| rig | tracker |";
		for (const char *j : body::kEvalJointNames)
			m << " " << j << " |";
		m << "\n|---|---|";
		for (int j = 0; j < body::kNumEvalJoints; ++j)
			m << "---:|";
		m << "\n";
		for (const std::string &rig : s.rigs)
			for (const std::string &t : s.trackers) {
				std::array<Stat, body::kNumEvalJoints> js;
				int n = 0;
				for (const Run &r : runs)
					if (!r.ood && r.rig == rig && r.tracker == t) {
						n++;
						for (int j = 0; j < body::kNumEvalJoints; ++j)
							js[size_t(j)].add(r.joint[size_t(j)]);
					}
				if (!n)
					continue;
				m << "| " << rig << " | " << t << " |";
				for (int j = 0; j < body::kNumEvalJoints; ++j)
					m << " " << fmt("%.0f", js[size_t(j)].mean()) << " |";
				m << "\n";
			}
	}
	// The out-of-model flag on the held-out takes of the config's own motion:
	// every flagged frame is a false alarm.
	if (anyIn) {
		m << "\n### Out-of-model flag on the held-out takes (false alarms)\n\n"
		  << "| rig | tracker | runs | frames | flagged frames | runs with a flag |\n"
		  << "|---|---|---:|---:|---:|---:|\n";
		for (const std::string &rig : s.rigs)
			for (const std::string &t : s.trackers) {
				int n = 0, frames = 0, flagged = 0, runsFlagged = 0;
				for (const Run &r : runs)
					if (!r.ood && r.rig == rig && r.tracker == t) {
						n++;
						frames += r.gtFrames;
						flagged += r.flagged;
						runsFlagged += r.flagged > 0 ? 1 : 0;
					}
				if (!n)
					continue;
				m << "| " << rig << " | " << t << " | " << n << " | " << frames << " | " << flagged
				  << " (" << fmt("%.2f%%", frames ? 100.0 * flagged / frames : NAN) << ") | "
				  << runsFlagged << " |\n";
			}
	}
	// Out of model.
	bool anyOod = false;
	for (const Run &r : runs)
		anyOod = anyOod || r.ood;
	if (anyOod) {
		m << "\n### Out-of-model motion (`"
		  << (s.oodClip.empty() ? "" : fs::path(s.oodClip.back()).stem().string()) << "`, labelled frames";
		for (const auto &[a, b] : s.oodFrames)
			m << " " << a << "-" << b;
		m << ", model of every take)\n\n"
		  << "| rig | tracker | runs | mean mm in-model frames | mean mm out-of-model frames | > 150 mm | flagged "
		     "frames | flag recall | flag precision | onsets flagged | frames to flag (mean) |\n"
		  << "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
		for (const std::string &rig : s.rigs)
			for (const std::string &t : s.trackers) {
				Stat in, out, share;
				int n = 0, hit = 0, total = 0, flagged = 0, right = 0, frames = 0, onsets = 0,
				    onsetsFlagged = 0;
				double delay = 0;
				for (const Run &r : runs)
					if (r.ood && r.rig == rig && r.tracker == t) {
						n++;
						in.add(r.meanIn);
						out.add(r.meanOut);
						share.add(100.0 * r.share150);
						hit += r.recallHit;
						total += r.recallTotal;
						right += r.flaggedRight;
						flagged += r.flagged;
						frames += r.gtFrames;
						onsets += r.onsets;
						onsetsFlagged += r.onsetsFlagged;
						delay += r.onsetDelaySum;
					}
				if (!n)
					continue;
				m << "| " << rig << " | " << t << " | " << n << " | " << fmt("%.1f", in.mean()) << " | "
				  << fmt("%.1f", out.mean()) << " | " << fmt("%.1f%%", share.mean()) << " | "
				  << fmt("%.1f%%", frames ? 100.0 * flagged / frames : NAN) << " | "
				  << (total ? fmt("%.2f", double(hit) / total) : "-") << " | "
				  << (flagged ? fmt("%.2f", double(right) / flagged) : "- (never flagged)") << " | "
				  << onsetsFlagged << " of " << onsets << " | "
				  << (onsetsFlagged ? fmt("%.1f", delay / onsetsFlagged) : "-") << " |\n";
			}
	}
	return m.str();
}

std::string json(const Settings &s, const std::vector<Run> &runs, double cpuTotal)
{
	std::ostringstream j;
	auto num = [](double v) {
		if (!std::isfinite(v))
			return std::string("null");
		char b[48];
		snprintf(b, sizeof(b), "%.3f", v);
		return std::string(b);
	};
	j << "{\"config\":\"" << s.config << "\",\"seeds\":" << s.seeds << ",\"seed_base\":" << s.seedBase
	  << ",\"particles\":" << s.particles << ",\"params\":{";
	for (size_t i = 0; i < s.params.size(); ++i)
		j << (i ? "," : "") << "\"" << s.params[i].first << "\":" << num(s.params[i].second);
	j << "},\"segment_frames\":" << s.segmentFrames << ",\"background_frames\":" << s.backgroundFrames
	  << ",\"forced_loss\":" << (s.forceLoss ? "true" : "false") << ",\"cpu_seconds\":" << num(cpuTotal)
	  << ",\"runs\":[";
	for (size_t i = 0; i < runs.size(); ++i) {
		const Run &r = runs[i];
		j << (i ? ",\n" : "\n") << "{\"take\":\"" << r.take << "\",\"rig\":\"" << r.rig << "\",\"tracker\":\""
		  << r.tracker << "\",\"seed\":" << r.seed << ",\"out_of_model_clip\":" << (r.ood ? "true" : "false")
		  << ",\"start_frame\":" << r.start << ",\"place_x_mm\":" << num(r.placeX)
		  << ",\"place_z_mm\":" << num(r.placeZ) << ",\"place_yaw_deg\":" << num(r.placeYawDeg)
		  << ",\"frames\":" << r.frames << ",\"gt_frames\":" << r.gtFrames
		  << ",\"mean_error_mm\":" << num(r.mean) << ",\"median_error_mm\":" << num(r.median)
		  << ",\"share_over_150mm\":" << num(r.share150) << ",\"lost_frames\":" << r.lost
		  << ",\"reacquisition_frames\":" << r.reacq << ",\"heading_error_deg\":" << num(r.headingDeg)
		  << ",\"reversed_frames\":" << r.reversed << ",\"longest_reversed_run\":" << r.longestReversed
		  << ",\"evidence_floor_mm\":" << num(r.evidenceFloor) << ",\"model_floor_mm\":" << num(r.modelFloor)
		  << ",\"cpu_ms_per_frame\":" << num(r.cpuMsPerFrame)
		  << ",\"pipeline_ms_per_frame\":" << num(r.pipelineMs) << ",\"fps\":" << num(r.fps)
		  << ",\"flagged_out_of_model\":" << r.flagged << ",\"joint_error_mm\":[";
		for (int k = 0; k < body::kNumEvalJoints; ++k)
			j << (k ? "," : "") << num(r.joint[size_t(k)]);
		j << "]";
		if (r.ood)
			j << ",\"mean_error_in_model_mm\":" << num(r.meanIn)
			  << ",\"mean_error_out_of_model_mm\":" << num(r.meanOut) << ",\"recall_hit\":" << r.recallHit
			  << ",\"recall_total\":" << r.recallTotal << ",\"flagged\":" << r.flagged
			  << ",\"flagged_right\":" << r.flaggedRight << ",\"onsets\":" << r.onsets
			  << ",\"onsets_flagged\":" << r.onsetsFlagged
			  << ",\"onset_delay_sum\":" << num(r.onsetDelaySum);
		j << "}";
	}
	j << "\n]}\n";
	return j.str();
}

bool parseRanges(const std::string &v, std::vector<std::pair<int, int>> &out)
{
	std::stringstream ss(v);
	std::string item;
	while (std::getline(ss, item, ',')) {
		int a = 0, b = 0;
		char dash = 0;
		std::stringstream is(item);
		if (!(is >> a >> dash >> b) || dash != '-' || a < 0 || b < a)
			return false;
		out.push_back({ a, b });
	}
	return !out.empty();
}

const char kUsageText[] =
	"usage: pirouette bench suite CONFIG.yaml --out DIR [--seeds N] [--seed-base B] [--rigs sim4,sim5]\n"
	"             [--trackers ours,fomm,pose-vlmm,apf,latent-apf] [--particles 500] [--param NAME=V ...]\n"
	"             [--segment-frames 90]\n"
	"             [--background-frames 25] [--takes NAME,...] [--no-forced-loss] [--no-appearance]\n"
	"             [--no-budget] [--ood-clip ASF,AMC --ood-frames A-B[,C-D] [--ood-only]] [--quick] [-v]\n"
	"  leave-one-take-out accuracy suite (docs/results.md); --quick: 2 seeds, ours only\n";

} // namespace

int benchSuite(int argc, char **argv)
{
	Settings s;
	bool seedsGiven = false, trackersGiven = false;
	ArgReader args("pirouette bench suite", argc, argv);
	while (args.next()) {
		if (args.is("--help") || args.is("-h")) {
			printf("%s", kUsageText);
			return 0;
		} else if (args.is("--out"))
			args.value(s.out);
		else if (args.is("--seeds")) {
			args.intValue(s.seeds, 1, 10000);
			seedsGiven = true;
		} else if (args.is("--seed-base"))
			args.u64Value(s.seedBase);
		else if (args.is("--rigs"))
			args.stringList(s.rigs);
		else if (args.is("--trackers")) {
			if (args.stringList(s.trackers))
				for (const std::string &t : s.trackers)
					if (firmware::TrackerKind k; !firmware::parseTrackerKind(t.c_str(), k))
						args.fail(std::string("--trackers: expected ") +
							  firmware::kTrackerKindNames + ", got '" + t + "'");
			trackersGiven = true;
		} else if (args.is("--takes"))
			args.stringList(s.takes);
		else if (args.is("--particles"))
			args.intValue(s.particles, 1, 1 << 20);
		else if (args.is("--param")) {
			// Tracker parameters (pirouette track --param), for every run.
			std::string v, err;
			firmware::TrackerOptions o;
			if (args.value(v) && !firmware::parseTrackerParam(v.c_str(), o, &err))
				args.fail(err);
			s.params.insert(s.params.end(), o.params.begin(), o.params.end());
		} else if (args.is("--segment-frames"))
			args.intValue(s.segmentFrames, 1, 1'000'000);
		else if (args.is("--background-frames"))
			args.intValue(s.backgroundFrames, 21, 100'000);
		else if (args.is("--no-forced-loss"))
			s.forceLoss = false;
		else if (args.is("--no-appearance"))
			s.appearance = false;
		else if (args.is("--no-budget"))
			s.budget = false;
		else if (args.is("--quick"))
			s.quick = true;
		else if (args.is("--ood-only"))
			s.oodOnly = true;
		else if (args.is("-v") || args.is("--verbose"))
			s.verbose = true;
		else if (args.is("--ood-clip")) {
			if (args.stringList(s.oodClip) && s.oodClip.size() != 2)
				args.fail("--ood-clip: expected ASF,AMC");
		} else if (args.is("--ood-frames")) {
			std::string v;
			if (args.value(v) && !parseRanges(v, s.oodFrames))
				args.fail("--ood-frames: expected A-B[,C-D...] (motion frames at the rig rate), got '" +
					  v + "'");
		} else if (!args.positional(s.config))
			args.unknown();
	}
	if (!args.failed() && (s.config.empty() || s.out.empty()))
		args.fail("CONFIG and --out are required");
	if (!args.failed() && s.oodClip.empty() != s.oodFrames.empty())
		args.fail("--ood-clip and --ood-frames go together");
	if (!args.failed() && s.oodOnly && s.oodClip.empty())
		args.fail("--ood-only needs --ood-clip");
	if (args.failed()) {
		fprintf(stderr, "%s (see `pirouette bench suite --help`)\n", args.error().c_str());
		return 2;
	}
	if (s.quick) {
		if (!seedsGiven)
			s.seeds = 2;
		if (!trackersGiven)
			s.trackers = { "ours" };
	}
	const double cpu0 = processCpuSeconds();
	FILE *log = stderr;
	if (!s.verbose && !getenv("PIROUETTE_LOG"))
		log::setAllLevels(log::Level::Warn); // the per-run replay/evidence info lines
	try {
		const learn::TrainConfig base = learn::loadTrainConfig(s.config);
		if (base.clips.size() < 2)
			throw std::runtime_error(s.config + ": leave-one-take-out needs at least 2 clips");
		for (const learn::ClipSpec &c : base.clips)
			if (c.startFrame != 0 || c.endFrame >= 0)
				throw std::runtime_error(s.config + ": " + takeName(c) +
							 ": clips with frame ranges are not supported by the suite");
		for (const std::string &t : s.takes) {
			bool found = false;
			for (const learn::ClipSpec &c : base.clips)
				found = found || takeName(c) == t;
			if (!found)
				throw std::runtime_error("--takes: '" + t + "' is not a take of " + s.config);
		}
		// Rig names are files next to the config's folder (config/rigs/NAME.yaml).
		s.rigDir = (fs::path(s.config).parent_path() / ".." / "rigs").lexically_normal().string() + "/";
		fs::create_directories(s.out + "/models");
		fs::create_directories(s.out + "/rec");
		std::vector<Run> runs;
		auto writeOutputs = [&](const std::vector<Run> &rs) {
			const double cpu = processCpuSeconds() - cpu0;
			writeFile(s.out + "/suite.md", markdown(s, rs, cpu));
			writeFile(s.out + "/suite.json", json(s, rs, cpu));
			std::ostringstream csv;
			csv << "take,rig,tracker,seed,start_frame,mean_error_mm,share_over_150mm,heading_error_deg,"
			       "reversed_frames,longest_reversed_run,lost_frames,reacquisition_frames,evidence_floor_mm,"
			       "model_floor_mm,cpu_ms_per_frame,flagged_out_of_model\n";
			for (const Run &r : rs)
				csv << r.take << "," << r.rig << "," << r.tracker << "," << r.seed << "," << r.start
				    << "," << fmt("%.2f", r.mean) << "," << fmt("%.4f", r.share150) << ","
				    << fmt("%.2f", r.headingDeg) << "," << r.reversed << "," << r.longestReversed << ","
				    << r.lost << "," << r.reacq << "," << fmt("%.2f", r.evidenceFloor) << ","
				    << fmt("%.2f", r.modelFloor) << "," << fmt("%.2f", r.cpuMsPerFrame) << ","
				    << r.flagged << "\n";
			writeFile(s.out + "/runs.csv", csv.str());
		};
		auto rigPath = [&](const std::string &rig) {
			return rig.find('/') != std::string::npos ? rig : s.rigDir + rig + ".yaml";
		};
		auto quiet = [](learn::TrainConfig c) {
			c.writePngs = false;
			c.gplvm.threads = 1;
			c.uncertainty.threads = 1;
			c.cluster.threads = 1;
			return c;
		};
		// Every take's model first, then seed by seed over the takes, so
		// that the tables written after each seed cover every take.
		struct Take {
			const learn::ClipSpec *held = nullptr;
			std::string name, model;
			std::unique_ptr<firmware::TrackerBundle> bundle;
			uint64_t len = 0, seg = 0;
		};
		std::vector<Take> heldOut;
		for (size_t ti = 0; ti < base.clips.size(); ++ti) {
			Take tk;
			tk.held = &base.clips[ti];
			tk.name = takeName(*tk.held);
			if (s.oodOnly ||
			    (!s.takes.empty() && std::find(s.takes.begin(), s.takes.end(), tk.name) == s.takes.end()))
				continue;
			learn::TrainConfig cfg = quiet(base);
			cfg.clips.erase(cfg.clips.begin() + ptrdiff_t(ti));
			fprintf(log, "take %s (%zu of %zu)\n", tk.name.c_str(), ti + 1, base.clips.size());
			tk.model = trainCached(cfg, s.out + "/models/without-" + tk.name, log);
			tk.bundle = std::make_unique<firmware::TrackerBundle>();
			std::string err;
			if (s.budget && !tk.bundle->build(tk.model, 30.f, firmware::TrackerOptions{}, &err))
				throw std::runtime_error(err);
			// The take's length at the rig rate (both rigs share it).
			firmware::SimMotion probe;
			loadMotion({ tk.held->skeleton, tk.held->motion }, firmware::MotionOptions{}, probe);
			tk.len = probe.frames;
			tk.seg = std::min<uint64_t>(tk.len, uint64_t(s.segmentFrames));
			heldOut.push_back(std::move(tk));
		}
		for (int si = 1; si <= s.seeds; ++si) {
			for (Take &tk : heldOut) {
				const learn::ClipSpec &held = *tk.held;
				const std::string &take = tk.name;
				const std::string &model = tk.model;
				const firmware::TrackerBundle &bundle = *tk.bundle;
				const uint64_t seg = tk.seg;
				std::string err;
				const uint64_t seed = s.seedBase + uint64_t(si);
				const uint64_t h = mix(seed ^ mix(hashString(take)));
				const uint64_t start = (h >> 11) % (tk.len - seg + 1);
				for (const std::string &rig : s.rigs) {
					RenderJob job;
					job.clip = { held.skeleton, held.motion };
					job.rigPath = rigPath(rig);
					job.out = s.out + "/rec/" + take + "-" + fs::path(rig).stem().string() + "-s" +
						  std::to_string(seed);
					job.seed = (long long)seed;
					job.bgFrames = s.backgroundFrames;
					job.motion.start = start;
					job.motion.frames = seg;
					firmware::placementFromSeed(mix(h + 1), kPlaceRadiusMm, job.motion);
					if (s.appearance)
						job.motion.shape = job.motion.shape.withAppearance(mix(h + 2));
					renderCached(job, s.appearance ? std::to_string(mix(h + 2)) : "default", log);
					double ev = -1, mf = -1;
					if (s.budget) {
						ev = cachedNumber(job.out + "/evidence_floor_mm.txt", [&] {
							double v = -1;
							std::string e;
							if (!evidenceFloorMm(job.out, v, &e))
								throw std::runtime_error(e);
							return v;
						});
						std::string e;
						if (!modelFloorMm(job.out, bundle, mf, &e))
							throw std::runtime_error(e);
					}
					std::vector<uint64_t> loss;
					if (s.forceLoss && seg >= 4)
						loss.push_back(uint64_t(s.backgroundFrames) + seg / 2);
					for (const std::string &t : s.trackers) {
						Run r;
						r.take = take;
						r.rig = fs::path(rig).stem().string();
						r.tracker = t;
						r.seed = int(seed);
						r.start = start;
						r.placeX = job.motion.placeXMm;
						r.placeZ = job.motion.placeZMm;
						r.placeYawDeg = job.motion.placeYawRad * 180.0 / M_PI;
						r.evidenceFloor = ev;
						r.modelFloor = mf;
						if (!track(s, job.out, model, r, loss, nullptr, &err))
							throw std::runtime_error(err);
						fprintf(log,
							"  %s %s seed %llu %s: mean %.1f mm, > 150 %.1f%%, heading %.1f°, "
							"longest reversed %d, lost %d, re-acq %d, %.1f ms CPU/frame (floors: "
							"evidence %.1f, model %.1f)\n",
							take.c_str(), r.rig.c_str(), (unsigned long long)seed,
							t.c_str(), r.mean, 100.0 * r.share150, r.headingDeg,
							r.longestReversed, r.lost, r.reacq, r.cpuMsPerFrame, ev, mf);
						runs.push_back(r);
					}
				}
			}
			writeOutputs(runs);
		}
		if (!s.oodClip.empty()) {
			learn::TrainConfig cfg = quiet(base);
			fprintf(log, "out-of-model clip %s\n", s.oodClip.back().c_str());
			const std::string model = trainCached(cfg, s.out + "/models/all", log);
			firmware::SimMotion probe;
			loadMotion(s.oodClip, firmware::MotionOptions{}, probe);
			std::vector<bool> label(probe.frames, false);
			for (const auto &[a, b] : s.oodFrames)
				for (int k = a; k <= b && k < int(label.size()); ++k)
					label[size_t(k)] = true;
			const std::string stem = fs::path(s.oodClip.back()).stem().string();
			for (int si = 1; si <= s.seeds; ++si) {
				const uint64_t seed = s.seedBase + uint64_t(si);
				const uint64_t h = mix(seed ^ mix(hashString(stem)));
				for (const std::string &rig : s.rigs) {
					RenderJob job;
					job.clip = s.oodClip;
					job.rigPath = rigPath(rig);
					job.out = s.out + "/rec/" + stem + "-" + fs::path(rig).stem().string() + "-s" +
						  std::to_string(seed);
					job.seed = (long long)seed;
					job.bgFrames = s.backgroundFrames;
					firmware::placementFromSeed(mix(h + 1), kPlaceRadiusMm, job.motion);
					if (s.appearance)
						job.motion.shape = job.motion.shape.withAppearance(mix(h + 2));
					renderCached(job, s.appearance ? std::to_string(mix(h + 2)) : "default", log);
					for (const std::string &t : s.trackers) {
						Run r;
						r.ood = true;
						r.take = stem;
						r.rig = fs::path(rig).stem().string();
						r.tracker = t;
						r.seed = int(seed);
						r.placeX = job.motion.placeXMm;
						r.placeZ = job.motion.placeZMm;
						r.placeYawDeg = job.motion.placeYawRad * 180.0 / M_PI;
						std::string err;
						if (!track(s, job.out, model, r, {}, &label, &err))
							throw std::runtime_error(err);
						fprintf(log,
							"  %s %s seed %llu %s: in-model %.1f mm, out-of-model %.1f mm, flagged %d "
							"(%d right), recall %d of %d\n",
							stem.c_str(), r.rig.c_str(), (unsigned long long)seed,
							t.c_str(), r.meanIn, r.meanOut, r.flagged, r.flaggedRight,
							r.recallHit, r.recallTotal);
						runs.push_back(r);
					}
				}
			}
		}
		writeOutputs(runs);
		const double cpu = processCpuSeconds() - cpu0;
		const std::string md = markdown(s, runs, cpu);
		printf("%s", md.c_str());
		fprintf(log, "wrote %s/suite.md, suite.json, runs.csv (%.0f s CPU)\n", s.out.c_str(), cpu);
		return 0;
	} catch (const std::exception &e) {
		fprintf(stderr, "pirouette bench suite: %s\n", e.what());
		return 1;
	}
}

} // namespace pirouette::cli
