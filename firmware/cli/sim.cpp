// SPDX-License-Identifier: Apache-2.0
// `pirouette sim render|play`: recordings from the simulated rig and their
// replay through the HAL (docs/simulator.md, docs/recording-format.md).
//
// The split that keeps `hal` free of tracking: hal_sim renders posed
// primitives; sim_motion.h (which links tracker_body/tracker_mocap) turns a
// clip into poses and primitives; this file writes the recording and the
// ground truth.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "pirouette/body/body.h"
#include "pirouette/common/rig.h"
#include "pirouette/mocap/mocap.h"
#include "pirouette/replay/replay.h"
#include "pirouette/replay/writer.h"
#include "pirouette/sim/config.h"
#include "pirouette/sim/figure.h"
#include "pirouette/sim/world.h"

#include "cli/command.h"
#include "sim_motion.h"

namespace {

using namespace pirouette;
namespace fs = std::filesystem;

const char *kUsage =
	"usage: pirouette sim <sub> ...\n"
	"  render CLIP --rig RIG.yaml --out DIR [options]   write a recording (docs/recording-format.md)\n"
	"  play DIR [--timing fast|recorded|realtime] [--format rgb|bgr|grey] [-v]\n"
	"                                                   replay a recording through the HAL\n"
	"CLIP: a BVH file, or an ASF and its AMC (either order), or `synthetic` (a walker, no file).\n"
	"render options:\n"
	"  --faults FILE          sim config: noise, drift, shadows, faults (docs/simulator.md)\n"
	"  --seed N               overrides the config's seed (same seed -> byte-identical output)\n"
	"  --frames N             render only the first N motion frames at the rig rate\n"
	"  --background-frames N  empty-scene frames first (default: config, 30)\n"
	"  --shape NAME           subject shape: default slim heavy tall short (model mismatch)\n"
	"  --girth X --limb-scale X --torso-width X   fine shape control (1 = default body)\n"
	"  --masks                also write true silhouettes to mask<i>/\n"
	"  --no-center            keep the clip's root position (default: centre its mean XZ at 0)\n"
	"  --no-ground            keep the clip's height (default: lowest shoe point of the clip on Y = 0)\n"
	"  --no-bvh               do not write groundtruth.bvh\n"
	"  --unit-mm U            mm per BVH unit (default: guessed)\n"
	"  --force                replace DIR if it exists\n";

double number(const char *opt, const char *v, double lo, double hi)
{
	char *end = nullptr;
	const double x = std::strtod(v, &end);
	if (!end || *end || !std::isfinite(x) || x < lo || x > hi)
		throw std::runtime_error(std::string(opt) + ": expected a number in [" + std::to_string(lo) + ", " +
					 std::to_string(hi) + "], got '" + v + "'");
	return x;
}

// Writes ground truth per row and hands the sim's true masks to the writer.
struct Hook : replay::CaptureHook {
	const firmware::SimMotion *motion = nullptr;
	sim::SimWorld *world = nullptr;
	bool masks = false;
	void masksFor(const hal::FrameBuffer *const *frames, int n, const uint8_t **out) override
	{
		if (!masks)
			return;
		for (int i = 0; i < n; ++i)
			out[i] = frames[i] ? world->camera(i).maskOf(*frames[i]) : nullptr;
	}
	bool onRow(uint64_t frame, uint64_t slot, bool background, replay::RecordingWriter &w) override
	{
		if (background)
			return true;
		std::array<Eigen::Vector3d, body::kNumEvalJoints> j;
		motion->skeleton(slot, &j);
		for (int k = 0; k < body::kNumEvalJoints; ++k)
			w.addGroundTruth(frame, body::kEvalJointNames[static_cast<size_t>(k)],
					 j[static_cast<size_t>(k)].data());
		return true;
	}
};

int render(int argc, char **argv)
{
	std::vector<std::string> pos;
	std::string rigPath, out, faults, shapeName = "default";
	long long seed = -1, frames = -1, bgFrames = -1;
	double girth = -1, limb = -1, torso = -1, unitMm = 0;
	bool masks = false, center = true, ground = true, bvh = true, force = false;
	for (int i = 2; i < argc; ++i) {
		const std::string s = argv[i];
		auto value = [&]() -> const char * {
			if (i + 1 >= argc)
				throw std::runtime_error(s + ": needs a value");
			return argv[++i];
		};
		if (s == "--rig")
			rigPath = value();
		else if (s == "--out")
			out = value();
		else if (s == "--faults")
			faults = value();
		else if (s == "--seed")
			seed = static_cast<long long>(number("--seed", value(), 0, 9e15));
		else if (s == "--frames")
			frames = static_cast<long long>(number("--frames", value(), 1, 1e7));
		else if (s == "--background-frames")
			bgFrames = static_cast<long long>(number("--background-frames", value(), 0, 1e5));
		else if (s == "--shape")
			shapeName = value();
		else if (s == "--girth")
			girth = number("--girth", value(), 0.3, 3);
		else if (s == "--limb-scale")
			limb = number("--limb-scale", value(), 0.5, 2);
		else if (s == "--torso-width")
			torso = number("--torso-width", value(), 0.3, 3);
		else if (s == "--unit-mm")
			unitMm = number("--unit-mm", value(), 1e-6, 1e6);
		else if (s == "--masks")
			masks = true;
		else if (s == "--no-center")
			center = false;
		else if (s == "--no-ground")
			ground = false;
		else if (s == "--no-bvh")
			bvh = false;
		else if (s == "--force")
			force = true;
		else if (s.size() > 1 && s[0] == '-')
			throw std::runtime_error("unknown option '" + s + "'");
		else
			pos.push_back(s);
	}
	if (pos.empty() || rigPath.empty() || out.empty()) {
		fputs(kUsage, stderr);
		return 2;
	}
	common::Rig rig;
	std::string err;
	if (!common::loadRig(rigPath, rig, &err))
		throw std::runtime_error(err);
	sim::SimConfig cfg;
	if (!faults.empty() && !sim::loadSimConfig(faults, rig.cameraCount(), cfg, &err))
		throw std::runtime_error(err);
	cfg.cameras.resize(static_cast<size_t>(rig.cameraCount()));
	if (seed >= 0)
		cfg.seed = static_cast<uint64_t>(seed);
	if (bgFrames >= 0)
		cfg.backgroundFrames = static_cast<int>(bgFrames);

	firmware::SimMotion motion;
	firmware::MotionOptions mo;
	mo.rateHz = rig.frameRateHz;
	mo.background = static_cast<uint64_t>(cfg.backgroundFrames);
	mo.bvhUnitMm = unitMm;
	mo.center = center;
	mo.ground = ground;
	if (!sim::BodyShape::preset(shapeName.c_str(), mo.shape))
		throw std::runtime_error("--shape: expected default, slim, heavy, tall or short, got '" + shapeName +
					 "'");
	if (girth > 0)
		mo.shape.girth = static_cast<float>(girth);
	if (torso > 0)
		mo.shape.torsoWidth = static_cast<float>(torso);
	if (limb > 0)
		mo.shape.limbLength = static_cast<float>(limb);
	if (pos[0] == "synthetic")
		bvh = false;
	mo.frames = frames > 0 ? static_cast<uint64_t>(frames) : 0;
	std::string note;
	firmware::loadMotion(pos, mo, motion, &note);
	if (!note.empty())
		fprintf(stderr, "pirouette sim render: %s (--no-ground keeps it)\n", note.c_str());
	const std::string &clipName = motion.clipName;

	sim::SimWorld world;
	Status s = world.init(rig, cfg, &motion);
	if (!s)
		throw std::runtime_error(std::string("sim world: ") + s.message());
	world.setRenderMasks(masks);
	hal::TriggerConfig tc;
	tc.rateNum = static_cast<uint32_t>(std::lround(rig.frameRateHz * 1000));
	tc.rateDen = 1000;
	if (!world.trigger().configure(tc) || !world.trigger().start())
		throw std::runtime_error("sim trigger: configure/start failed");
	std::vector<hal::Camera *> cams;
	for (int i = 0; i < world.cameraCount(); ++i) {
		hal::CameraConfig cc;
		cc.width = static_cast<uint32_t>(rig.cameras[static_cast<size_t>(i)].imageWidth);
		cc.height = static_cast<uint32_t>(rig.cameras[static_cast<size_t>(i)].imageHeight);
		cc.fpsNum = tc.rateNum;
		cc.fpsDen = tc.rateDen;
		cc.bufferCount = 8; // frames of up to ~4 open edges are held by capture()
		Status c = world.camera(i).configure(cc);
		if (!c || !(c = world.camera(i).start()))
			throw std::runtime_error(std::string(world.camera(i).name()) + ": " + c.message());
		cams.push_back(&world.camera(i));
	}
	replay::RecordingWriter writer;
	if (!writer.begin(out, rig, force, &err))
		throw std::runtime_error(err);
	replay::CaptureOptions co;
	co.slots = motion.background + motion.frames;
	co.backgroundSlots = motion.background;
	Hook hook;
	hook.motion = &motion;
	hook.world = &world;
	hook.masks = masks;
	replay::CaptureStats stats;
	const auto t0 = std::chrono::steady_clock::now();
	s = replay::capture(world.trigger(), cams.data(), world.cameraCount(), world.clock(), co, writer, &hook, stats,
			    &err);
	if (!s)
		throw std::runtime_error(err);
	if (bvh) {
		std::vector<body::Pose<double>> used(motion.poses.begin(),
						     motion.poses.begin() + static_cast<long>(motion.frames));
		mocap::writeBvh(writer.tmpDir() + "/groundtruth.bvh", motion.model, used, rig.frameRateHz);
	}
	replay::RecordingMeta meta;
	meta.generator = std::string("pirouette sim render ") + PIROUETTE_VERSION;
	meta.clip = clipName;
	meta.seed = cfg.seed;
	if (!writer.finish(meta, &err))
		throw std::runtime_error(err);
	const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
	printf("%s: %llu frames (%llu background, %llu motion), %d cameras, seed %llu, %.2f s\n", out.c_str(),
	       static_cast<unsigned long long>(stats.rows), static_cast<unsigned long long>(motion.background),
	       static_cast<unsigned long long>(motion.frames), world.cameraCount(),
	       static_cast<unsigned long long>(cfg.seed), secs);
	for (int i = 0; i < world.cameraCount(); ++i)
		printf("  %s: dropped %llu, late %llu\n", world.camera(i).name(),
		       static_cast<unsigned long long>(stats.dropped[static_cast<size_t>(i)]),
		       static_cast<unsigned long long>(stats.late[static_cast<size_t>(i)]));
	return 0;
}

int play(int argc, char **argv)
{
	std::string dir, timing = "fast", format = "rgb";
	bool verbose = false;
	for (int i = 2; i < argc; ++i) {
		const std::string s = argv[i];
		if ((s == "--timing" || s == "--format") && i + 1 < argc)
			(s == "--timing" ? timing : format) = argv[++i];
		else if (s == "-v" || s == "--verbose")
			verbose = true;
		else if (s.size() > 1 && s[0] == '-')
			throw std::runtime_error("unknown option '" + s + "'");
		else
			dir = s;
	}
	if (dir.empty()) {
		fputs(kUsage, stderr);
		return 2;
	}
	if (timing != "fast" && timing != "recorded" && timing != "realtime")
		throw std::runtime_error("--timing: expected fast, recorded (virtual clock) or realtime, got '" +
					 timing + "'");
	hal::PixelFormat fmt;
	if (format == "rgb")
		fmt = hal::PixelFormat::Rgb24;
	else if (format == "bgr")
		fmt = hal::PixelFormat::Bgr24;
	else if (format == "grey" || format == "gray")
		fmt = hal::PixelFormat::Grey;
	else
		throw std::runtime_error("--format: expected rgb, bgr or grey, got '" + format + "'");
	replay::Recording rec;
	std::string err;
	if (!rec.open(dir, &err))
		throw std::runtime_error(err);
	sim::SimClock virtualClock;
	replay::MonotonicClock wall;
	hal::Clock &clock =
		timing == "realtime" ? static_cast<hal::Clock &>(wall) : static_cast<hal::Clock &>(virtualClock);
	replay::ReplaySession session(rec, clock,
				      timing == "fast" ? replay::Timing::AsFastAsPossible : replay::Timing::Recorded);
	const int n = session.cameraCount();
	if (!session.trigger().start())
		throw std::runtime_error("replay trigger: start failed");
	for (int i = 0; i < n; ++i) {
		hal::CameraConfig cc;
		cc.width = static_cast<uint32_t>(rec.rig().cameras[static_cast<size_t>(i)].imageWidth);
		cc.height = static_cast<uint32_t>(rec.rig().cameras[static_cast<size_t>(i)].imageHeight);
		cc.format = fmt;
		Status c = session.camera(i).configure(cc);
		if (!c || !(c = session.camera(i).start()))
			throw std::runtime_error(std::string(session.camera(i).name()) + ": " + c.message());
	}
	std::vector<uint64_t> got(static_cast<size_t>(n)), dropped(static_cast<size_t>(n)),
		late(static_cast<size_t>(n)), ioErrors(static_cast<size_t>(n));
	std::vector<double> offsetSum(static_cast<size_t>(n));
	std::vector<hal::FrameBuffer> held(static_cast<size_t>(n));
	std::vector<bool> haveHeld(static_cast<size_t>(n));
	uint64_t sets = 0, background = 0;
	const auto t0 = std::chrono::steady_clock::now();
	const int64_t c0 = clock.nowNs();
	for (;;) {
		hal::TriggerEdge e;
		if (!session.trigger().waitEdge(e, 1'000'000'000))
			break;
		const replay::RecordingRow &row = rec.rows()[static_cast<size_t>(sets)];
		background += row.background;
		++sets;
		int present = 0;
		for (int i = 0; i < n; ++i) {
			const size_t k = static_cast<size_t>(i);
			hal::FrameBuffer f;
			bool have = false;
			if (haveHeld[k]) {
				if (held[k].triggerSeq == e.seq) {
					f = held[k];
					haveHeld[k] = false;
					have = true;
				}
			} else {
				Status d = session.camera(i).dequeue(f, 200'000'000);
				if (d) {
					if (f.triggerSeq == e.seq) {
						have = true;
					} else {
						held[k] = f;
						haveHeld[k] = true;
					}
				} else if (d.code() == -EIO) {
					++ioErrors[k];
				}
			}
			if (!have) {
				++dropped[k];
				continue;
			}
			++got[k];
			++present;
			late[k] += (f.flags & hal::kFrameLate) != 0;
			offsetSum[k] += static_cast<double>(f.exposureMidNs - e.timestampNs);
			if (!session.camera(i).release(f))
				++ioErrors[k];
		}
		if (verbose)
			printf("frame %llu seq %llu t %.3f ms: %d/%d cameras%s\n",
			       static_cast<unsigned long long>(row.frame), static_cast<unsigned long long>(e.seq),
			       static_cast<double>(e.timestampNs - c0) * 1e-6, present, n,
			       row.background ? " (background)" : "");
	}
	const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
	printf("%s: %llu frame sets (%llu background) in %.3f s wall, %.3f s clock (%s)\n", dir.c_str(),
	       static_cast<unsigned long long>(sets), static_cast<unsigned long long>(background), secs,
	       static_cast<double>(clock.nowNs() - c0) * 1e-9, timing.c_str());
	bool ok = sets == rec.rows().size();
	for (int i = 0; i < n; ++i) {
		const size_t k = static_cast<size_t>(i);
		printf("  %s: %llu frames, %llu missing, %llu late, %llu unreadable, mean exposure offset %.3f ms\n",
		       session.camera(i).name(), static_cast<unsigned long long>(got[k]),
		       static_cast<unsigned long long>(dropped[k]), static_cast<unsigned long long>(late[k]),
		       static_cast<unsigned long long>(ioErrors[k]),
		       got[k] ? offsetSum[k] / static_cast<double>(got[k]) * 1e-6 : 0.0);
		ok = ok && ioErrors[k] == 0;
	}
	std::vector<replay::GroundTruthFrame> gt;
	if (fs::exists(dir + "/groundtruth.csv")) {
		std::array<const char *, 15> names;
		std::copy(body::kEvalJointNames.begin(), body::kEvalJointNames.end(), names.begin());
		if (!rec.loadGroundTruth(names, gt, &err))
			throw std::runtime_error(err);
		printf("  groundtruth.csv: %zu frames\n", gt.size());
	}
	return ok ? 0 : 1;
}

int run(int argc, char **argv)
{
	if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
		fputs(kUsage, argc < 2 ? stderr : stdout);
		return argc < 2 ? 2 : 0;
	}
	try {
		if (!strcmp(argv[1], "render"))
			return render(argc, argv);
		if (!strcmp(argv[1], "play"))
			return play(argc, argv);
		fprintf(stderr, "pirouette sim: unknown subcommand '%s'\n%s", argv[1], kUsage);
		return 2;
	} catch (const std::exception &e) {
		fprintf(stderr, "pirouette sim %s: %s\n", argv[1], e.what());
		return 1;
	}
}

} // namespace

static const pirouette::cli::Registrar kReg{ { "sim", "simulated rig: render recordings, play them through the HAL",
					       run } };
