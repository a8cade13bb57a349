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
#include "cli/sim_render.h"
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
	"  --frames N             render only N motion frames at the rig rate (default: to the clip's end)\n"
	"  --start S | --start-frame N  the segment starts S seconds / N rig-rate frames into the clip\n"
	"  --place-seed S         place the segment at a random root XZ (disc of 600 mm) and heading\n"
	"  --offset-mm X,Z --yaw-deg A  place the segment's mean root XZ at (X, Z), turned by A about Y\n"
	"  --appearance-seed S    random skin, hair, clothes, sleeves (sim::BodyShape::withAppearance)\n"
	"  --background-frames N  empty-scene frames first (default: config, 30)\n"
	"  --shape NAME           subject shape: default slim heavy tall short (model mismatch)\n"
	"  --girth X --limb-scale X --torso-width X   fine shape control (1 = default body)\n"
	"  --masks                also write true silhouettes to mask<i>/\n"
	"  --no-center            keep the clip's root position (default: centre its mean XZ at 0)\n"
	"  --no-ground            keep the clip's height (default: lowest ankle of the clip 80 mm above Y = 0)\n"
	"  --no-bvh               do not write groundtruth.bvh\n"
	"  --unit-mm U            mm per BVH unit (default: guessed)\n"
	"  --force                replace DIR if it exists\n"
	"Progress goes to stderr every 2 s; the summary to stdout.\n";

double number(const char *opt, const char *v, double lo, double hi)
{
	char *end = nullptr;
	const double x = std::strtod(v, &end);
	if (!end || *end || !std::isfinite(x) || x < lo || x > hi)
		throw cli::UsageError(std::string(opt) + ": expected a number in [" + std::to_string(lo) + ", " +
				      std::to_string(hi) + "], got '" + v + "'");
	return x;
}

int render(int argc, char **argv)
{
	cli::RenderJob job;
	std::string shapeName = "default";
	long long frames = -1, startFrame = -1, placeSeed = -1, appearanceSeed = -1;
	double startSeconds = -1, girth = -1, limb = -1, torso = -1;
	double offX = 0, offZ = 0, yawDeg = 0;
	bool offset = false, yaw = false;
	firmware::MotionOptions &mo = job.motion;
	for (int i = 2; i < argc; ++i) {
		const std::string s = argv[i];
		auto value = [&]() -> const char * {
			if (i + 1 >= argc)
				throw cli::UsageError(s + ": needs a value");
			return argv[++i];
		};
		if (s == "--rig")
			job.rigPath = value();
		else if (s == "--out")
			job.out = value();
		else if (s == "--faults")
			job.faults = value();
		else if (s == "--seed")
			job.seed = static_cast<long long>(number("--seed", value(), 0, 9e15));
		else if (s == "--frames")
			frames = static_cast<long long>(number("--frames", value(), 1, 1e7));
		else if (s == "--start")
			startSeconds = number("--start", value(), 0, 1e6);
		else if (s == "--start-frame")
			startFrame = static_cast<long long>(number("--start-frame", value(), 0, 1e9));
		else if (s == "--place-seed")
			placeSeed = static_cast<long long>(number("--place-seed", value(), 0, 9e15));
		else if (s == "--appearance-seed")
			appearanceSeed = static_cast<long long>(number("--appearance-seed", value(), 0, 9e15));
		else if (s == "--offset-mm") {
			const std::string v = value();
			const size_t comma = v.find(',');
			if (comma == std::string::npos)
				throw cli::UsageError("--offset-mm: expected X,Z in mm, got '" + v + "'");
			offX = number("--offset-mm", v.substr(0, comma).c_str(), -1e5, 1e5);
			offZ = number("--offset-mm", v.substr(comma + 1).c_str(), -1e5, 1e5);
			offset = true;
		} else if (s == "--yaw-deg") {
			yawDeg = number("--yaw-deg", value(), -360, 360);
			yaw = true;
		} else if (s == "--background-frames")
			job.bgFrames = static_cast<long long>(number("--background-frames", value(), 0, 1e5));
		else if (s == "--shape")
			shapeName = value();
		else if (s == "--girth")
			girth = number("--girth", value(), 0.3, 3);
		else if (s == "--limb-scale")
			limb = number("--limb-scale", value(), 0.5, 2);
		else if (s == "--torso-width")
			torso = number("--torso-width", value(), 0.3, 3);
		else if (s == "--unit-mm")
			mo.bvhUnitMm = number("--unit-mm", value(), 1e-6, 1e6);
		else if (s == "--masks")
			job.masks = true;
		else if (s == "--no-center")
			mo.center = false;
		else if (s == "--no-ground")
			mo.ground = false;
		else if (s == "--no-bvh")
			job.bvh = false;
		else if (s == "--force")
			job.force = true;
		else if (s.size() > 1 && s[0] == '-')
			throw cli::UsageError("unknown option '" + s + "'");
		else
			job.clip.push_back(s);
	}
	if (job.clip.empty() || job.rigPath.empty() || job.out.empty())
		throw cli::UsageError(std::string("missing ") +
				      (job.clip.empty()      ? "CLIP"
				       : job.rigPath.empty() ? "--rig RIG.yaml"
							     : "--out DIR") +
				      " (see `pirouette sim --help`)");
	if (startSeconds >= 0 && startFrame >= 0)
		throw cli::UsageError("--start and --start-frame: give one of them");
	if (placeSeed >= 0 && (offset || yaw))
		throw cli::UsageError("--place-seed and --offset-mm/--yaw-deg: give one of them");
	if (!sim::BodyShape::preset(shapeName.c_str(), mo.shape))
		throw cli::UsageError("--shape: expected default, slim, heavy, tall or short, got '" + shapeName + "'");
	if (girth > 0)
		mo.shape.girth = static_cast<float>(girth);
	if (torso > 0)
		mo.shape.torsoWidth = static_cast<float>(torso);
	if (limb > 0)
		mo.shape.limbLength = static_cast<float>(limb);
	if (appearanceSeed >= 0)
		mo.shape = mo.shape.withAppearance(static_cast<uint64_t>(appearanceSeed));
	mo.frames = frames > 0 ? static_cast<uint64_t>(frames) : 0;
	if (startFrame >= 0)
		mo.start = static_cast<uint64_t>(startFrame);
	job.startSeconds = startSeconds;
	if (placeSeed >= 0)
		firmware::placementFromSeed(static_cast<uint64_t>(placeSeed), cli::kPlaceRadiusMm, mo);
	else if (offset || yaw) {
		mo.place = true;
		mo.placeXMm = offX;
		mo.placeZMm = offZ;
		mo.placeYawRad = yawDeg * M_PI / 180.0;
	}
	cli::RenderResult r;
	job.progress = true;
	cli::renderRecording(job, r);
	if (!r.note.empty())
		fprintf(stderr, "pirouette sim render: %s (--no-ground keeps it)\n", r.note.c_str());
	printf("%s: %llu frames (%llu background, %llu motion), %d cameras, seed %llu, %.2f s\n", job.out.c_str(),
	       static_cast<unsigned long long>(r.rows), static_cast<unsigned long long>(r.background),
	       static_cast<unsigned long long>(r.motionFrames), r.cameras, static_cast<unsigned long long>(r.seed),
	       r.seconds);
	if (mo.place)
		printf("  placed at x %.0f mm, z %.0f mm, heading %+.1f deg; segment from motion frame %llu\n",
		       mo.placeXMm, mo.placeZMm, mo.placeYawRad * 180.0 / M_PI,
		       static_cast<unsigned long long>(r.startFrame));
	for (int i = 0; i < r.cameras; ++i)
		printf("  cam%d: dropped %llu, late %llu\n", i,
		       static_cast<unsigned long long>(r.dropped[static_cast<size_t>(i)]),
		       static_cast<unsigned long long>(r.late[static_cast<size_t>(i)]));
	return 0;
}

int play(int argc, char **argv)
{
	std::string dir, timing = "fast", format = "rgb";
	bool verbose = false;
	for (int i = 2; i < argc; ++i) {
		const std::string s = argv[i];
		if (s == "--timing" || s == "--format") {
			if (i + 1 >= argc)
				throw cli::UsageError(s + ": needs a value");
			(s == "--timing" ? timing : format) = argv[++i];
		} else if (s == "-v" || s == "--verbose")
			verbose = true;
		else if (s.size() > 1 && s[0] == '-')
			throw cli::UsageError("unknown option '" + s + "'");
		else if (dir.empty())
			dir = s;
		else
			throw cli::UsageError("unexpected argument '" + s + "'");
	}
	if (dir.empty())
		throw cli::UsageError("missing DIR, the recording (see `pirouette sim --help`)");
	if (timing != "fast" && timing != "recorded" && timing != "realtime")
		throw cli::UsageError("--timing: expected fast, recorded (virtual clock) or realtime, got '" + timing +
				      "'");
	hal::PixelFormat fmt;
	if (format == "rgb")
		fmt = hal::PixelFormat::Rgb24;
	else if (format == "bgr")
		fmt = hal::PixelFormat::Bgr24;
	else if (format == "grey" || format == "gray")
		fmt = hal::PixelFormat::Grey;
	else
		throw cli::UsageError("--format: expected rgb, bgr or grey, got '" + format + "'");
	replay::Recording rec;
	std::string err;
	if (!rec.open(dir, &err))
		throw std::runtime_error(err);
	hal::VirtualClock virtualClock;
	replay::MonotonicClock wall;
	hal::Clock &clock =
		timing == "realtime" ? static_cast<hal::Clock &>(wall) : static_cast<hal::Clock &>(virtualClock);
	replay::ReplaySession session(rec, clock,
				      timing == "fast" ? replay::Timing::AsFastAsPossible : replay::Timing::Recorded);
	const int n = session.cameraCount();
	if (!session.trigger().configure(hal::TriggerConfig{}) || !session.trigger().start())
		throw std::runtime_error("replay trigger: configure/start failed");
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
	if (argc < 2 || cli::wantsHelp(argc, argv, 1)) {
		fputs(kUsage, argc < 2 ? stderr : stdout);
		return argc < 2 ? 2 : 0;
	}
	try {
		if (!strcmp(argv[1], "render"))
			return render(argc, argv);
		if (!strcmp(argv[1], "play"))
			return play(argc, argv);
		fprintf(stderr, "pirouette sim: unknown subcommand '%s'\n", argv[1]);
		return 2;
	} catch (const cli::UsageError &e) {
		fprintf(stderr, "pirouette sim %s: %s\n", argv[1], e.what());
		return 2;
	} catch (const std::exception &e) {
		fprintf(stderr, "pirouette sim %s: %s\n", argv[1], e.what());
		return 1;
	}
}

} // namespace

static const pirouette::cli::Subcommand kSubs[] = { { "render" }, { "play" }, { nullptr } };
static const pirouette::cli::Registrar kReg{ { "sim", "simulated rig: render recordings, play them through the HAL",
					       run, kSubs } };
