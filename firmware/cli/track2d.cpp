// SPDX-License-Identifier: Apache-2.0
// `pirouette track2d RECORDING --model M --camera C --out DIR`: the paper's
// monocular experiment (§7): the same particle filter and dynamics, with the
// likelihood from squared distances between given 2-D joint positions and the
// particles' projected evaluation joints (core::KeypointScorer) instead of the
// image evidence. The 2-D joints come from a file (--keypoints, e.g. an
// external 2-D detector's output) or are the ground truth projected into
// camera C with Gaussian pixel noise. --gt-root pins the root position to the
// ground truth's (the paper's helped test). The run starts at the ground
// truth's root and heading. Writes DIR/poses.csv (groundtruth.csv layout),
// DIR/errors.csv and DIR/summary.json (DIR.tmp-<pid>, renamed at the end).

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "pirouette/core/blob_scorer.h"
#include "pirouette/core/keypoint_scorer.h"
#include "pirouette/core/rng.h"

#include "cli/command.h"
#include "loop_replay.h"

namespace fs = std::filesystem;

namespace pirouette::cli {

namespace {

using Keypoints = std::array<std::array<float, 2>, body::kNumEvalJoints>;
using Visible = std::array<bool, body::kNumEvalJoints>;

void usage(FILE *f)
{
	fprintf(f, "usage: pirouette track2d RECORDING --model M --out DIR [options]\n"
		   "  --camera C        camera whose 2-D joints drive the filter (default 0)\n"
		   "  --keypoints FILE  2-D joints, CSV `frame,joint,u,v` (pixels, groundtruth.csv joint names);\n"
		   "                    default: the ground truth projected into camera C plus noise\n"
		   "  --noise PX        pixel noise sigma of the projected ground truth (default 2)\n"
		   "  --joints a,b,...  use only these joints (default: all 15; the paper used 5)\n"
		   "  --sigma PX        likelihood pixel scale (default 5)\n"
		   "  --gt-root         pin the root position to the ground truth (the paper's helped test)\n"
		   "  --tracker K       ours | fomm | pose-vlmm | apf (default ours)\n"
		   "  --particles N, --seed S, --frames N, --param NAME=V (as pirouette track)\n");
}

// Reads `frame,joint,u,v`; names a bad line and what was expected.
bool readKeypoints(const std::string &path, std::map<uint64_t, std::pair<Keypoints, Visible>> &out, std::string &err)
{
	std::ifstream f(path);
	if (!f) {
		err = path + ": cannot open";
		return false;
	}
	std::string line;
	int n = 0;
	while (std::getline(f, line)) {
		++n;
		if (line.empty() || (n == 1 && line.rfind("frame", 0) == 0))
			continue;
		std::stringstream ss(line);
		std::string fr, name, u, v;
		if (!std::getline(ss, fr, ',') || !std::getline(ss, name, ',') || !std::getline(ss, u, ',') ||
		    !std::getline(ss, v)) {
			err = path + ":" + std::to_string(n) + ": expected `frame,joint,u,v`";
			return false;
		}
		const int j = body::evalJointIndex(name.c_str());
		char *e1 = nullptr, *e2 = nullptr, *e3 = nullptr;
		const unsigned long long frame = strtoull(fr.c_str(), &e1, 10);
		const float pu = strtof(u.c_str(), &e2), pv = strtof(v.c_str(), &e3);
		if (j < 0 || *e1 || *e2 || *e3 || !std::isfinite(pu) || !std::isfinite(pv)) {
			err = path + ":" + std::to_string(n) +
			      ": expected a frame number, one of the 15 joint names "
			      "(groundtruth.csv) and two finite pixel coordinates";
			return false;
		}
		auto &slot = out[frame];
		slot.first[size_t(j)] = { pu, pv };
		slot.second[size_t(j)] = true;
	}
	return true;
}

int runTrack2d(int argc, char **argv)
{
	std::string recording, modelPath, outDir, keypointFile, joints;
	firmware::TrackerOptions topt;
	int camera = 0, maxFrames = 0;
	float noise = 2.f, sigma = 5.f;
	bool gtRoot = false;
	for (int i = 1; i < argc; ++i) {
		const std::string a = argv[i];
		auto next = [&](const char *what) -> const char * {
			if (i + 1 >= argc) {
				fprintf(stderr, "pirouette track2d: %s needs a value\n", what);
				exit(2);
			}
			return argv[++i];
		};
		if (a == "--help" || a == "-h") {
			usage(stdout);
			return 0;
		} else if (a == "--model")
			modelPath = next("--model");
		else if (a == "--out")
			outDir = next("--out");
		else if (a == "--camera")
			camera = atoi(next("--camera"));
		else if (a == "--keypoints")
			keypointFile = next("--keypoints");
		else if (a == "--noise")
			noise = float(atof(next("--noise")));
		else if (a == "--sigma")
			sigma = float(atof(next("--sigma")));
		else if (a == "--joints")
			joints = next("--joints");
		else if (a == "--gt-root")
			gtRoot = true;
		else if (a == "--particles")
			topt.particles = atoi(next("--particles"));
		else if (a == "--seed")
			topt.seed = strtoull(next("--seed"), nullptr, 10);
		else if (a == "--param") {
			std::string perr;
			if (!firmware::parseTrackerParam(next("--param"), topt, &perr)) {
				fprintf(stderr, "pirouette track2d: %s\n", perr.c_str());
				return 2;
			}
		} else if (a == "--frames")
			maxFrames = atoi(next("--frames"));
		else if (a == "--tracker") {
			const char *k = next("--tracker");
			if (!firmware::parseTrackerKind(k, topt.kind)) {
				fprintf(stderr,
					"pirouette track2d: --tracker: expected ours, fomm, pose-vlmm or apf, got '%s'\n",
					k);
				return 2;
			}
		} else if (!a.empty() && a[0] == '-') {
			fprintf(stderr, "pirouette track2d: unknown option %s\n", a.c_str());
			usage(stderr);
			return 2;
		} else if (recording.empty())
			recording = a;
		else {
			usage(stderr);
			return 2;
		}
	}
	if (recording.empty() || modelPath.empty() || outDir.empty()) {
		usage(stderr);
		return 2;
	}
	if (!(sigma > 0.f) || !(noise >= 0.f)) {
		fprintf(stderr, "pirouette track2d: --sigma must be > 0 and --noise >= 0\n");
		return 2;
	}

	replay::Recording rec;
	std::string err;
	if (Status s = rec.open(recording, &err); !s) {
		fprintf(stderr, "pirouette track2d: %s\n", err.c_str());
		return 1;
	}
	const common::Rig &rig = rec.rig();
	if (camera < 0 || camera >= rig.cameraCount()) {
		fprintf(stderr, "pirouette track2d: --camera %d: the recording's rig has cameras 0..%d\n", camera,
			rig.cameraCount() - 1);
		return 2;
	}
	std::vector<replay::GroundTruthFrame> gt;
	if (Status s = rec.loadGroundTruth(body::kEvalJointNames, gt, &err); !s || gt.empty()) {
		fprintf(stderr, "pirouette track2d: %s: needs groundtruth.csv for the start and the errors (%s)\n",
			recording.c_str(), err.c_str());
		return 1;
	}
	Visible use{};
	use.fill(joints.empty());
	for (std::stringstream ss(joints); !joints.empty() && ss.good();) {
		std::string name;
		std::getline(ss, name, ',');
		const int j = body::evalJointIndex(name.c_str());
		if (j < 0) {
			fprintf(stderr, "pirouette track2d: --joints: '%s' is not one of the 15 joint names\n",
				name.c_str());
			return 2;
		}
		use[size_t(j)] = true;
	}
	std::map<uint64_t, std::pair<Keypoints, Visible>> given;
	if (!keypointFile.empty() && !readKeypoints(keypointFile, given, err)) {
		fprintf(stderr, "pirouette track2d: %s\n", err.c_str());
		return 1;
	}

	firmware::TrackerBundle bundle;
	if (Status s = bundle.build(modelPath, float(rig.frameRateHz), topt, &err); !s) {
		fprintf(stderr, "pirouette track2d: %s\n", err.c_str());
		return 1;
	}
	core::PoseTracker &tracker = *bundle.tracker;
	const common::Projector proj = rig.cameras[size_t(camera)].projector();
	core::KeypointScorer scorer;
	scorer.init(bundle.body, proj, sigma);
	core::Rng rng(topt.seed * 7919u + 17u);

	std::vector<std::array<std::array<float, 3>, body::kNumEvalJoints>> est;
	std::vector<double> errs;
	std::vector<uint64_t> frames;
	bool started = false;
	for (const replay::GroundTruthFrame &g : gt) {
		if (maxFrames > 0 && int(frames.size()) >= maxFrames)
			break;
		Keypoints px{};
		Visible vis{};
		if (!keypointFile.empty()) {
			auto it = given.find(g.frame);
			if (it != given.end()) {
				px = it->second.first;
				vis = it->second.second;
			}
		} else {
			for (int j = 0; j < body::kNumEvalJoints; ++j) {
				const auto &w = g.jointsMm[size_t(j)];
				float u, v;
				if (g.present[size_t(j)] && proj.project(float(w[0]), float(w[1]), float(w[2]), u, v)) {
					px[size_t(j)] = { u + noise * rng.normal(), v + noise * rng.normal() };
					vis[size_t(j)] = true;
				}
			}
		}
		for (int j = 0; j < body::kNumEvalJoints; ++j)
			vis[size_t(j)] = vis[size_t(j)] && use[size_t(j)];
		if (!started) {
			tracker.reinitialise(hintFromGroundTruth(bundle.body, g));
			started = true;
		} else if (Status s = tracker.predict(); !s) {
			fprintf(stderr, "pirouette track2d: predict: %s\n", s.message());
			return 1;
		}
		float root[3] = { float(g.jointsMm[body::JPelvis][0]), float(g.jointsMm[body::JPelvis][1]),
				  float(g.jointsMm[body::JPelvis][2]) };
		scorer.setObservation(px, vis);
		scorer.setRootOverride(gtRoot ? root : nullptr);
		if (Status s = tracker.update(scorer); !s) {
			fprintf(stderr, "pirouette track2d: update: %s\n", s.message());
			return 1;
		}
		core::Pose pose = tracker.estimate().pose;
		if (gtRoot)
			for (int c = 0; c < 3; ++c)
				pose.rootPos[c] = root[c];
		body::Pose<float> bp;
		core::poseFromEstimate(pose, bp);
		body::FkResult<float> fk;
		body::forwardKinematics(bundle.body, bp, fk);
		std::array<std::array<float, 3>, body::kNumEvalJoints> e{};
		double sum = 0;
		for (int j = 0; j < body::kNumEvalJoints; ++j) {
			double d2 = 0;
			for (int c = 0; c < 3; ++c) {
				e[size_t(j)][size_t(c)] = fk.joints[size_t(j)][c];
				const double d = double(fk.joints[size_t(j)][c]) - g.jointsMm[size_t(j)][size_t(c)];
				d2 += d * d;
			}
			sum += std::sqrt(d2);
		}
		est.push_back(e);
		errs.push_back(sum / body::kNumEvalJoints);
		frames.push_back(g.frame);
	}

	double mean = 0;
	int over = 0;
	for (double e : errs) {
		mean += e;
		over += e > 150.0;
	}
	mean /= double(std::max<size_t>(1, errs.size()));
	std::vector<double> sorted = errs;
	std::sort(sorted.begin(), sorted.end());
	const double median = sorted.empty() ? 0.0 : sorted[sorted.size() / 2];

	const fs::path out(outDir), tmp = out.string() + ".tmp-" + std::to_string(getpid());
	std::error_code ec;
	fs::remove_all(tmp, ec);
	fs::create_directories(tmp, ec);
	if (ec) {
		fprintf(stderr, "pirouette track2d: cannot create %s: %s\n", tmp.c_str(), ec.message().c_str());
		return 1;
	}
	{
		std::ofstream p(tmp / "poses.csv"), e(tmp / "errors.csv"), s(tmp / "summary.json");
		p << "frame,joint,x,y,z\n";
		e << "frame,mean_error_mm\n";
		char line[200];
		for (size_t i = 0; i < frames.size(); ++i) {
			for (int j = 0; j < body::kNumEvalJoints; ++j) {
				snprintf(line, sizeof(line), "%llu,%s,%.1f,%.1f,%.1f\n", (unsigned long long)frames[i],
					 body::kEvalJointNames[size_t(j)], est[i][size_t(j)][0], est[i][size_t(j)][1],
					 est[i][size_t(j)][2]);
				p << line;
			}
			snprintf(line, sizeof(line), "%llu,%.1f\n", (unsigned long long)frames[i], errs[i]);
			e << line;
		}
		snprintf(line, sizeof(line),
			 "{\"tracker\":\"%s\",\"particles\":%d,\"camera\":%d,\"gt_root\":%s,\"frames\":%zu,"
			 "\"mean_error_mm\":%.2f,\"median_error_mm\":%.2f,\"share_over_150mm\":%.4f}\n",
			 tracker.name(), tracker.particleCount(), camera, gtRoot ? "true" : "false", frames.size(),
			 mean, median, frames.empty() ? 0.0 : double(over) / double(frames.size()));
		s << line;
		if (!p || !e || !s) {
			fprintf(stderr, "pirouette track2d: cannot write into %s\n", tmp.c_str());
			return 1;
		}
	}
	fs::remove_all(out, ec);
	fs::rename(tmp, out, ec);
	if (ec) {
		fprintf(stderr, "pirouette track2d: cannot rename %s to %s: %s\n", tmp.c_str(), out.c_str(),
			ec.message().c_str());
		return 1;
	}
	printf("%s, %d particles, camera %d%s: %zu frames; 3-D error over 15 joints: mean %.1f mm, median %.1f mm, "
	       "%.1f%% of frames > 150 mm\n",
	       tracker.name(), tracker.particleCount(), camera, gtRoot ? ", ground-truth root" : "", frames.size(),
	       mean, median, frames.empty() ? 0.0 : 100.0 * over / double(frames.size()));
	return 0;
}

} // namespace

static const Registrar kReg{ { "track2d", "track from 2-D joint positions in one camera (§7 monocular mode)",
			       runTrack2d } };

} // namespace pirouette::cli
