// SPDX-License-Identifier: Apache-2.0
#include "pirouette/sim/config.h"

#include <algorithm>
#include <set>

#include <opencv2/core.hpp>

#include "pirouette/common/config_reader.h"
#include "pirouette/common/log.h"

namespace pirouette::sim {
namespace {

// The first error, through the one config reader ("file:line: field: what").
struct Ctx {
	common::ConfigReader *reader;
	std::string *error;
	Status fail(const std::string &field, const std::string &expected) const
	{
		reader->fail(field, expected);
		return report();
	}
	Status report() const
	{
		if (error) // the caller reports it (once)
			*error = reader->error();
		else
			PLOG(Sim, Error, "%s", reader->error().c_str());
		return Status::error(-EINVAL, "sim config: bad field");
	}
};

bool isNumber(const cv::FileNode &n) { return n.isReal() || n.isInt(); }

Status checkKeys(const Ctx &c, const cv::FileNode &map, const std::string &where, std::set<std::string> allowed)
{
	for (const std::string &k : map.keys())
		if (!allowed.count(k))
			return c.fail(where + k, "unknown key (see docs/simulator.md)");
	return Status::ok();
}

Status num(const Ctx &c, const cv::FileNode &map, const std::string &where, const char *key, double &out)
{
	const cv::FileNode n = map[key];
	if (n.empty())
		return Status::ok();
	if (!isNumber(n))
		return c.fail(where + key, "expected a number");
	out = static_cast<double>(n);
	return Status::ok();
}

Status numbers(const Ctx &c, const cv::FileNode &map, const std::string &where, const char *key,
	       std::vector<double> &out, size_t exact = 0)
{
	out.clear();
	const cv::FileNode n = map[key];
	if (n.empty())
		return Status::ok();
	if (!n.isSeq())
		return c.fail(where + key, "expected a sequence of numbers, e.g. [ 1, 2 ]");
	for (auto it = n.begin(); it != n.end(); ++it) {
		if (!isNumber(*it))
			return c.fail(where + key, "expected a sequence of numbers");
		out.push_back(static_cast<double>(*it));
	}
	if (exact && out.size() != exact)
		return c.fail(where + key, "expected " + std::to_string(exact) + " numbers");
	return Status::ok();
}

Status frames(const Ctx &c, const cv::FileNode &map, const std::string &where, const char *key,
	      std::vector<uint64_t> &out)
{
	std::vector<double> v;
	Status s = numbers(c, map, where, key, v);
	if (!s)
		return s;
	out.clear();
	for (double d : v) {
		if (d < 0 || d != static_cast<double>(static_cast<uint64_t>(d)))
			return c.fail(where + key, "expected non-negative integer frame numbers");
		out.push_back(static_cast<uint64_t>(d));
	}
	std::sort(out.begin(), out.end());
	return Status::ok();
}

Status probability(const Ctx &c, const std::string &field, double p)
{
	if (!(p >= 0.0 && p <= 1.0))
		return c.fail(field, "expected a probability in [0, 1]");
	return Status::ok();
}

#define TRY(x)                                                                                                         \
	do {                                                                                                           \
		Status s_ = (x);                                                                                       \
		if (!s_)                                                                                               \
			return s_;                                                                                     \
	} while (0)

Status readCamera(const Ctx &c, const cv::FileNode &n, const std::string &w, CameraSimConfig &cam)
{
	TRY(num(c, n, w, "offset_us", cam.offsetUs));
	TRY(num(c, n, w, "jitter_us", cam.jitterUs));
	TRY(num(c, n, w, "exposure_ms", cam.exposureMs));
	TRY(num(c, n, w, "readout_ms", cam.readoutMs));
	TRY(num(c, n, w, "noise_sigma", cam.noiseSigma));
	TRY(num(c, n, w, "drop_probability", cam.dropProbability));
	TRY(probability(c, w + "drop_probability", cam.dropProbability));
	TRY(frames(c, n, w, "drop_frames", cam.dropFrames));
	TRY(num(c, n, w, "late_probability", cam.lateProbability));
	TRY(probability(c, w + "late_probability", cam.lateProbability));
	TRY(frames(c, n, w, "late_frames", cam.lateFrames));
	TRY(num(c, n, w, "late_ms", cam.lateMs));
	double dieAt = static_cast<double>(cam.dead.from), reviveAt = static_cast<double>(cam.dead.to);
	TRY(num(c, n, w, "die_at", dieAt));
	TRY(num(c, n, w, "revive_at", reviveAt));
	cam.dead.from = static_cast<int64_t>(dieAt);
	cam.dead.to = static_cast<int64_t>(reviveAt);
	if (cam.dead.from >= 0 && cam.dead.to >= 0 && cam.dead.to <= cam.dead.from)
		return c.fail(w + "revive_at", "expected revive_at > die_at (or absent: never revives)");
	std::vector<double> v;
	TRY(numbers(c, n, w, "exposure_jumps", v));
	if (v.size() % 2)
		return c.fail(w + "exposure_jumps", "expected pairs [ frame, gain, frame, gain, ... ]");
	cam.exposureJumps.clear();
	for (size_t i = 0; i < v.size(); i += 2) {
		if (v[i] < 0 || !(v[i + 1] > 0))
			return c.fail(w + "exposure_jumps", "expected frame >= 0 and gain > 0");
		cam.exposureJumps.push_back({ static_cast<uint64_t>(v[i]), v[i + 1] });
	}
	std::sort(cam.exposureJumps.begin(), cam.exposureJumps.end(),
		  [](const ExposureJump &a, const ExposureJump &b) { return a.frame < b.frame; });
	TRY(numbers(c, n, w, "noise_burst", v));
	if (!v.empty()) {
		if (v.size() != 2 || v[0] < 0 || v[1] <= v[0])
			return c.fail(w + "noise_burst", "expected [ from, to ] with to > from >= 0");
		cam.noiseBurst.from = static_cast<int64_t>(v[0]);
		cam.noiseBurst.to = static_cast<int64_t>(v[1]);
	}
	TRY(num(c, n, w, "noise_burst_factor", cam.noiseBurstFactor));
	if (cam.exposureMs <= 0 || cam.readoutMs < 0 || cam.lateMs < 0 || cam.jitterUs < 0)
		return c.fail(w + "exposure_ms", "expected exposure_ms > 0, readout_ms, late_ms, jitter_us >= 0");
	return Status::ok();
}

const std::set<std::string> kCameraKeys = {
	"index",
	"offset_us",
	"jitter_us",
	"exposure_ms",
	"readout_ms",
	"noise_sigma",
	"drop_probability",
	"drop_frames",
	"late_probability",
	"late_frames",
	"late_ms",
	"die_at",
	"revive_at",
	"exposure_jumps",
	"noise_burst",
	"noise_burst_factor",
};

} // namespace

Status loadSimConfig(const std::string &path, int cameraCount, SimConfig &out, std::string *error)
{
	common::ConfigReader reader;
	Ctx c{ &reader, error };
	SimConfig cfg;
	cfg.cameras.assign(static_cast<size_t>(std::max(cameraCount, 0)), CameraSimConfig{});
	if (!reader.open(path, "sim config"))
		return c.report();
	try {
		const cv::FileNode root = reader.root();
		TRY(checkKeys(c, root, "",
			      { "seed", "noise_sigma", "illumination_drift", "drift_period_s", "shadows",
				"shadow_strength", "background_frames", "trigger", "camera_defaults", "cameras",
				"occluder" }));
		double seed = static_cast<double>(cfg.seed), bg = cfg.backgroundFrames, shadows = cfg.shadows ? 1 : 0;
		TRY(num(c, root, "", "seed", seed));
		if (seed < 0)
			return c.fail("seed", "expected a non-negative integer");
		cfg.seed = static_cast<uint64_t>(seed);
		TRY(num(c, root, "", "noise_sigma", cfg.noiseSigma));
		TRY(num(c, root, "", "illumination_drift", cfg.illuminationDrift));
		TRY(num(c, root, "", "drift_period_s", cfg.driftPeriodS));
		TRY(num(c, root, "", "shadows", shadows));
		cfg.shadows = shadows != 0;
		TRY(num(c, root, "", "shadow_strength", cfg.shadowStrength));
		TRY(num(c, root, "", "background_frames", bg));
		if (bg < 0 || bg > 100000)
			return c.fail("background_frames", "expected 0..100000");
		cfg.backgroundFrames = static_cast<int>(bg);
		if (cfg.noiseSigma < 0 || cfg.driftPeriodS <= 0)
			return c.fail("noise_sigma", "expected noise_sigma >= 0 and drift_period_s > 0");
		const cv::FileNode trig = root["trigger"];
		if (!trig.empty()) {
			if (!trig.isMap())
				return c.fail("trigger", "expected a map");
			TRY(checkKeys(c, trig, "trigger.", { "missed_pulses", "miss_probability" }));
			TRY(frames(c, trig, "trigger.", "missed_pulses", cfg.missedPulses));
			TRY(num(c, trig, "trigger.", "miss_probability", cfg.missProbability));
			TRY(probability(c, "trigger.miss_probability", cfg.missProbability));
		}
		const cv::FileNode defs = root["camera_defaults"];
		if (!defs.empty()) {
			if (!defs.isMap())
				return c.fail("camera_defaults", "expected a map");
			TRY(checkKeys(c, defs, "camera_defaults.", kCameraKeys));
			for (CameraSimConfig &cam : cfg.cameras)
				TRY(readCamera(c, defs, "camera_defaults.", cam));
		}
		const cv::FileNode cams = root["cameras"];
		if (!cams.empty()) {
			if (!cams.isSeq())
				return c.fail("cameras", "expected a sequence of maps with an `index`");
			int i = 0;
			for (auto it = cams.begin(); it != cams.end(); ++it, ++i) {
				const cv::FileNode n = *it;
				const std::string w = "cameras[" + std::to_string(i) + "].";
				if (!n.isMap())
					return c.fail(w.substr(0, w.size() - 1), "expected a map");
				TRY(checkKeys(c, n, w, kCameraKeys));
				if (!isNumber(n["index"]))
					return c.fail(w + "index", "expected the camera index in the rig");
				const int idx = static_cast<int>(n["index"]);
				if (idx < 0 || idx >= cameraCount)
					return c.fail(w + "index", "expected 0.." + std::to_string(cameraCount - 1) +
									   " (the rig has " +
									   std::to_string(cameraCount) + " cameras)");
				TRY(readCamera(c, n, w, cfg.cameras[static_cast<size_t>(idx)]));
			}
		}
		const cv::FileNode occ = root["occluder"];
		if (!occ.empty()) {
			if (!occ.isMap())
				return c.fail("occluder", "expected a map");
			TRY(checkKeys(c, occ, "occluder.", { "from", "to", "a", "b", "radius", "velocity", "colour" }));
			double from = 0, to = -1, radius = cfg.occluder.radiusMm;
			TRY(num(c, occ, "occluder.", "from", from));
			TRY(num(c, occ, "occluder.", "to", to));
			TRY(num(c, occ, "occluder.", "radius", radius));
			if (from < 0 || (to >= 0 && to <= from) || radius <= 0)
				return c.fail("occluder.from", "expected from >= 0, to > from (or absent), radius > 0");
			cfg.occluder.active.from = static_cast<int64_t>(from);
			cfg.occluder.active.to = static_cast<int64_t>(to);
			cfg.occluder.radiusMm = static_cast<float>(radius);
			std::vector<double> v;
			TRY(numbers(c, occ, "occluder.", "a", v, 3));
			for (size_t k = 0; k < v.size(); ++k)
				cfg.occluder.a[k] = static_cast<float>(v[k]);
			TRY(numbers(c, occ, "occluder.", "b", v, 3));
			for (size_t k = 0; k < v.size(); ++k)
				cfg.occluder.b[k] = static_cast<float>(v[k]);
			TRY(numbers(c, occ, "occluder.", "velocity", v, 3));
			for (size_t k = 0; k < v.size(); ++k)
				cfg.occluder.velocityMmS[k] = static_cast<float>(v[k]);
			TRY(numbers(c, occ, "occluder.", "colour", v, 3));
			for (size_t k = 0; k < v.size(); ++k)
				cfg.occluder.rgb[k] = static_cast<uint8_t>(std::clamp(v[k], 0.0, 255.0));
		}
	} catch (const std::exception &e) { // cv::Exception, or the parser's std::length_error / bad_alloc
		return c.fail("(parse)", std::string("not valid FileStorage YAML: ") + e.what());
	}
	out = std::move(cfg);
	return Status::ok();
}

} // namespace pirouette::sim
