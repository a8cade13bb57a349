// SPDX-License-Identifier: Apache-2.0
#include "cli/track_output.h"

#include <fcntl.h>
#include <stdio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pirouette/mocap/mocap.h"
#include "pirouette/replay/image_file_cv.h"

namespace fs = std::filesystem;

namespace pirouette::cli {

namespace {

constexpr int kBones[][2] = {
	{ body::JPelvis, body::JThorax },    { body::JThorax, body::JHead },   { body::JThorax, body::JLShoulder },
	{ body::JLShoulder, body::JLElbow }, { body::JLElbow, body::JLWrist }, { body::JThorax, body::JRShoulder },
	{ body::JRShoulder, body::JRElbow }, { body::JRElbow, body::JRWrist }, { body::JPelvis, body::JLHip },
	{ body::JLHip, body::JLKnee },       { body::JLKnee, body::JLAnkle },  { body::JPelvis, body::JRHip },
	{ body::JRHip, body::JRKnee },       { body::JRKnee, body::JRAnkle },
};

void drawOverlay(const common::Rig &rig, const replay::Recording &rec, uint64_t frame,
		 const std::array<std::array<float, 3>, body::kNumEvalJoints> &joints, const GroundTruthRow *gt,
		 const std::string &dir)
{
	for (int c = 0; c < rig.cameraCount(); ++c) {
		cv::Mat img;
		const common::CameraCalibration &cal = rig.cameras[size_t(c)];
		if (!replay::readImage(rec.imagePath(c, frame), cal.imageWidth, cal.imageHeight, img, nullptr))
			continue;
		if (img.channels() == 1)
			cv::cvtColor(img, img, cv::COLOR_GRAY2BGR);
		auto proj = [&](const float *p, cv::Point &out) {
			Eigen::Vector2d px;
			if (!rig.cameras[size_t(c)].project(Eigen::Vector3d(p[0], p[1], p[2]), px))
				return false;
			out = cv::Point(int(std::lround(px.x())), int(std::lround(px.y())));
			return true;
		};
		for (const auto &b : kBones) {
			cv::Point a, bb;
			if (gt) {
				float ga[3], gb[3];
				for (int k = 0; k < 3; ++k) {
					ga[k] = float(gt->joints[size_t(b[0])][size_t(k)]);
					gb[k] = float(gt->joints[size_t(b[1])][size_t(k)]);
				}
				if (proj(ga, a) && proj(gb, bb))
					cv::line(img, a, bb, cv::Scalar(0, 200, 0), 1, cv::LINE_AA);
			}
			if (proj(joints[size_t(b[0])].data(), a) && proj(joints[size_t(b[1])].data(), bb))
				cv::line(img, a, bb, cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
		}
		// Legend: what the lines are, which camera and frame.
		const double fs = img.cols >= 640 ? 0.5 : 0.35;
		const int lh = img.cols >= 640 ? 18 : 13;
		char label[96];
		snprintf(label, sizeof(label), "%s, frame %llu", cal.name.c_str(), (unsigned long long)frame);
		cv::rectangle(img, { 0, 0 }, { int(fs * 330), (gt ? 3 : 2) * lh + 4 }, cv::Scalar(255, 255, 255),
			      cv::FILLED);
		cv::putText(img, label, { 4, lh - 2 }, cv::FONT_HERSHEY_SIMPLEX, fs, cv::Scalar(0, 0, 0), 1,
			    cv::LINE_AA);
		cv::line(img, { 4, 2 * lh - 5 }, { 22, 2 * lh - 5 }, cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
		cv::putText(img, "tracked pose", { 26, 2 * lh - 1 }, cv::FONT_HERSHEY_SIMPLEX, fs, cv::Scalar(0, 0, 0),
			    1, cv::LINE_AA);
		if (gt) {
			cv::line(img, { 4, 3 * lh - 5 }, { 22, 3 * lh - 5 }, cv::Scalar(0, 200, 0), 1, cv::LINE_AA);
			cv::putText(img, "ground truth", { 26, 3 * lh - 1 }, cv::FONT_HERSHEY_SIMPLEX, fs,
				    cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
		}
		char name[64];
		snprintf(name, sizeof(name), "/cam%d_%06llu.png", c, (unsigned long long)frame);
		cv::imwrite(dir + name, img);
	}
}

// Error over time (the paper's Fig. 4 style): mean 3-D error per frame,
// untracked frames as red ticks at the top, 150 mm as a dashed line.
void plotErrors(const TrackRunResult &r, const std::string &path)
{
	const int W = 900, H = 390, L = 60, R = 20, T = 44, B = 60;
	cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
	double maxE = 200.0;
	uint64_t f0 = UINT64_MAX, f1 = 0;
	for (const TrackedFrame &t : r.frames) {
		if (!t.hasGroundTruth)
			continue;
		f0 = std::min(f0, t.frame);
		f1 = std::max(f1, t.frame);
		if (t.tracked)
			maxE = std::max(maxE, std::min(t.meanErrorMm, 1000.0));
	}
	if (f1 <= f0)
		return;
	maxE = std::ceil(maxE / 50.0) * 50.0;
	auto px = [&](uint64_t f) {
		return L + int(double(f - f0) / double(f1 - f0) * (W - L - R));
	};
	auto py = [&](double e) {
		return H - B - int(std::min(e, maxE) / maxE * (H - T - B));
	};
	for (double e = 0; e <= maxE; e += 50.0) {
		cv::line(img, { L, py(e) }, { W - R, py(e) }, cv::Scalar(230, 230, 230), 1);
		cv::putText(img, std::to_string(int(e)), { 8, py(e) + 4 }, cv::FONT_HERSHEY_SIMPLEX, 0.4,
			    cv::Scalar(0, 0, 0), 1);
	}
	for (int x = L; x < W - R; x += 12)
		cv::line(img, { x, py(150.0) }, { x + 6, py(150.0) }, cv::Scalar(0, 140, 255), 1);
	cv::Point prev(-1, -1);
	for (const TrackedFrame &t : r.frames) {
		if (!t.hasGroundTruth)
			continue;
		if (!t.tracked) {
			cv::line(img, { px(t.frame), T }, { px(t.frame), T + 8 }, cv::Scalar(0, 0, 255), 1);
			prev = { -1, -1 };
			continue;
		}
		const cv::Point p(px(t.frame), py(t.meanErrorMm));
		if (prev.x >= 0)
			cv::line(img, prev, p, cv::Scalar(160, 60, 0), 2, cv::LINE_AA);
		prev = p;
	}
	cv::rectangle(img, { L, T }, { W - R, H - B }, cv::Scalar(0, 0, 0), 1);
	char title[200];
	snprintf(title, sizeof(title),
		 "%s, %d particles: mean 3-D error over 15 joints (mm) per frame; mean %.1f, median %.1f",
		 r.trackerName.c_str(), r.particles, r.meanErrorMm, r.medianErrorMm);
	cv::putText(img, title, { L, 20 }, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
	// Frame ticks at 1, 2 or 5 x 10^k, about 10 over the run.
	const double raw = double(f1 - f0) / 10.0;
	const double mag = std::pow(10.0, std::floor(std::log10(std::max(raw, 1.0))));
	const uint64_t step = std::max<uint64_t>(1, uint64_t(raw / mag < 1.5   ? mag
							     : raw / mag < 3.5 ? 2 * mag
							     : raw / mag < 7.5 ? 5 * mag
									       : 10 * mag));
	for (uint64_t f = (f0 + step - 1) / step * step; f <= f1; f += step) {
		cv::line(img, { px(f), H - B }, { px(f), H - B + 5 }, cv::Scalar(0, 0, 0), 1);
		const std::string t = std::to_string(f);
		cv::putText(img, t, { px(f) - 4 * int(t.size()), H - B + 18 }, cv::FONT_HERSHEY_SIMPLEX, 0.4,
			    cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
	}
	cv::putText(img, "frame (recording frame number)", { L, H - B + 36 }, cv::FONT_HERSHEY_SIMPLEX, 0.42,
		    cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
	cv::putText(img, "error (mm)", { 8, T - 10 }, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1,
		    cv::LINE_AA);
	// Legend.
	int lx = L + 300;
	const int ly = H - 12;
	cv::line(img, { lx, ly - 4 }, { lx + 18, ly - 4 }, cv::Scalar(160, 60, 0), 2, cv::LINE_AA);
	cv::putText(img, "error, tracked frame", { lx + 22, ly }, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1,
		    cv::LINE_AA);
	lx += 180;
	cv::line(img, { lx, ly - 4 }, { lx + 6, ly - 4 }, cv::Scalar(0, 140, 255), 1);
	cv::line(img, { lx + 12, ly - 4 }, { lx + 18, ly - 4 }, cv::Scalar(0, 140, 255), 1);
	cv::putText(img, "150 mm", { lx + 22, ly }, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
	lx += 90;
	cv::line(img, { lx + 8, ly - 10 }, { lx + 8, ly - 2 }, cv::Scalar(0, 0, 255), 1);
	cv::putText(img, "frame not tracked (top ticks)", { lx + 14, ly }, cv::FONT_HERSHEY_SIMPLEX, 0.4,
		    cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
	cv::imwrite(path, img);
}

} // namespace

namespace {

// a == b or a is a parent directory of b (both absolute and normalised).
bool containsPath(const fs::path &a, const fs::path &b)
{
	auto ai = a.begin(), bi = b.begin();
	for (; ai != a.end(); ++ai, ++bi) {
		if (ai->empty() && std::next(ai) == a.end())
			break; // trailing separator
		if (bi == b.end() || *ai != *bi)
			return false;
	}
	return true;
}

fs::path normalised(const fs::path &p)
{
	std::error_code ec;
	fs::path r = fs::weakly_canonical(fs::absolute(p, ec), ec);
	if (ec)
		r = fs::absolute(p, ec).lexically_normal();
	return r;
}

} // namespace

bool checkOutputTarget(const std::string &outDir, const TrackOutputOptions &opt, std::string *error)
{
	std::error_code ec;
	if (outDir.empty()) {
		*error = "--out: expected a directory name";
		return false;
	}
	const fs::path out(outDir);
	const fs::file_status st = fs::symlink_status(out, ec);
	if (!fs::exists(st))
		return true;
	const bool emptyDir = fs::is_directory(st) && fs::is_empty(out, ec) && !ec;
	if (emptyDir)
		return true;
	if (!opt.force) {
		*error = "--out " + outDir +
			 ": exists and is not an empty directory; refusing to replace it (use --force)";
		return false;
	}
	// Even with --force: never the input, the working directory, "/", or a
	// directory holding one of them (through a symlink as well).
	std::vector<std::string> keep = opt.protectedPaths;
	keep.push_back(fs::current_path(ec).string());
	const fs::path targets[2] = { fs::absolute(out, ec).lexically_normal(), normalised(out) };
	for (const fs::path &t : targets) {
		if (t == t.root_path()) {
			*error = "--out " + outDir + ": refusing to replace the root directory";
			return false;
		}
		for (const std::string &k : keep) {
			if (k.empty())
				continue;
			if (containsPath(t, normalised(k)) || containsPath(t, fs::absolute(k, ec).lexically_normal())) {
				*error = "--out " + outDir +
					 ": refusing to replace it even with --force: it is or holds " + k;
				return false;
			}
		}
	}
	return true;
}

bool writeTrackOutputs(const std::string &outDir, const TrackRunResult &res, const TrackOutputOptions &opt,
		       std::string *error)
{
	if (!checkOutputTarget(outDir, opt, error))
		return false;
	const fs::path out(outDir);
	std::error_code ec;
	if (out.has_parent_path())
		fs::create_directories(out.parent_path(), ec);
	std::string tmpl = out.lexically_normal().string();
	while (tmpl.size() > 1 && tmpl.back() == '/')
		tmpl.pop_back();
	tmpl += ".tmp-XXXXXX";
	std::vector<char> buf(tmpl.begin(), tmpl.end());
	buf.push_back('\0');
	if (!mkdtemp(buf.data())) {
		*error = "cannot create " + tmpl + ": " + strerror(errno);
		return false;
	}
	const fs::path tmp(buf.data());
	if (opt.overlayEvery > 0)
		fs::create_directories(tmp / "overlay", ec);
	if (ec) {
		*error = "cannot create " + (tmp / "overlay").string() + ": " + ec.message();
		fs::remove_all(tmp, ec);
		return false;
	}
	auto fail = [&](const std::string &why) {
		*error = why;
		fs::remove_all(tmp, ec);
		return false;
	};
	{
		std::ofstream f(tmp / "poses.csv"), e(tmp / "errors.csv"), s(tmp / "summary.json");
		f << "frame,joint,x,y,z\n";
		char line[160];
		for (const TrackedFrame &t : res.frames) {
			if (!t.tracked)
				continue;
			for (int j = 0; j < body::kNumEvalJoints; ++j) {
				snprintf(line, sizeof(line), "%llu,%s,%.1f,%.1f,%.1f\n", (unsigned long long)t.frame,
					 body::kEvalJointNames[size_t(j)], t.joints[size_t(j)][0],
					 t.joints[size_t(j)][1], t.joints[size_t(j)][2]);
				f << line;
			}
		}
		e << "frame,tracked,confidence,mean_error_mm,max_error_mm,heading_error_deg,out_of_model\n";
		for (const TrackedFrame &t : res.frames) {
			if (!t.hasGroundTruth)
				continue;
			snprintf(line, sizeof(line), "%llu,%d,%.4f,%.1f,%.1f,%.1f,%d\n", (unsigned long long)t.frame,
				 t.tracked ? 1 : 0, t.confidence, t.tracked ? t.meanErrorMm : -1.0,
				 t.tracked ? t.maxErrorMm : -1.0, t.tracked ? t.headingErrorDeg : -1.0,
				 t.outOfModel ? 1 : 0);
			e << line;
		}
		s << opt.summaryJson << "\n";
		f.flush();
		e.flush();
		s.flush();
		if (!f || !e || !s)
			return fail("cannot write into " + tmp.string());
	}
	if (res.gtFrames > 0)
		plotErrors(res, (tmp / "errors.png").string());
	{
		std::vector<body::Pose<double>> poses;
		body::Pose<double> last;
		bool any = false;
		for (const TrackedFrame &t : res.frames) {
			if (t.tracked) {
				last = t.pose.cast<double>();
				any = true;
			}
			if (any)
				poses.push_back(last);
		}
		if (!poses.empty()) {
			try {
				mocap::writeBvh((tmp / "poses.bvh").string(), res.body.cast<double>(), poses, res.fps);
			} catch (const std::exception &ex) {
				return fail(std::string("writing poses.bvh: ") + ex.what());
			}
		}
	}
	if (opt.overlayFrom && opt.overlayEvery > 0) {
		int n = 0;
		for (const TrackedFrame &t : res.frames)
			if (t.tracked && (n++ % opt.overlayEvery) == 0)
				drawOverlay(opt.overlayFrom->rig(), *opt.overlayFrom, t.frame, t.joints,
					    t.hasGroundTruth ? &t.gt : nullptr, (tmp / "overlay").string());
	}
	// An existing target (allowed by checkOutputTarget) is moved aside first
	// and removed only once the new one is in place.
	fs::path aside;
	if (fs::exists(fs::symlink_status(out, ec))) {
		for (int attempt = 0; attempt < 16 && aside.empty(); ++attempt) {
			char name[32];
			snprintf(name, sizeof(name), ".old-%08x", unsigned(random()));
			const fs::path a = tmp.string() + name;
			if (renameat2(AT_FDCWD, out.c_str(), AT_FDCWD, a.c_str(), RENAME_NOREPLACE) == 0)
				aside = a;
			else if (errno != EEXIST)
				return fail("cannot move the old " + out.string() + " aside: " + strerror(errno));
		}
		if (aside.empty())
			return fail("cannot move the old " + out.string() + " aside");
	}
	if (renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, out.c_str(), RENAME_NOREPLACE) != 0) {
		const std::string why = strerror(errno);
		if (!aside.empty())
			(void)renameat2(AT_FDCWD, aside.c_str(), AT_FDCWD, out.c_str(), RENAME_NOREPLACE);
		return fail("cannot rename " + tmp.string() + " to " + out.string() + ": " + why);
	}
	if (!aside.empty())
		fs::remove_all(aside, ec);
	return true;
}

} // namespace pirouette::cli
