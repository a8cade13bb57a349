// SPDX-License-Identifier: Apache-2.0
#include "pirouette/replay/writer.h"

// GCC 12 reports a false -Wrestrict inside std::string concatenation at -O3
// (GCC bug 105651); nothing here copies overlapping memory.
#pragma GCC diagnostic ignored "-Wrestrict"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <system_error>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pirouette/common/log.h"

namespace pirouette::replay {
namespace fs = std::filesystem;

namespace {

Status fail(std::string *error, const std::string &msg)
{
	PLOG(Camera, Error, "%s", msg.c_str());
	if (error)
		*error = msg;
	return Status::error(-EIO, "recording writer: failed");
}

bool writeFile(const std::string &path, const std::string &text)
{
	std::ofstream out(path, std::ios::binary);
	out << text;
	return static_cast<bool>(out);
}

const std::vector<int> kPngParams = { cv::IMWRITE_PNG_COMPRESSION, 3 };

} // namespace

RecordingWriter::~RecordingWriter()
{
	if (open_) {
		std::error_code ec;
		fs::remove_all(tmp_, ec);
	}
}

Status RecordingWriter::begin(const std::string &dir, const common::Rig &rig, bool overwrite, std::string *error)
{
	std::error_code ec;
	if (fs::exists(dir, ec) && !overwrite)
		return fail(error, dir + ": exists (use --force to replace it)");
	dir_ = dir;
	overwrite_ = overwrite;
	cameras_ = rig.cameraCount();
	tmp_ = dir + ".tmp-" + std::to_string(getpid());
	fs::remove_all(tmp_, ec);
	if (!fs::create_directories(tmp_, ec))
		return fail(error, tmp_ + ": cannot create directory: " + ec.message());
	open_ = true;
	for (int i = 0; i < cameras_; ++i)
		if (!fs::create_directory(tmp_ + "/cam" + std::to_string(i), ec))
			return fail(error, tmp_ + "/cam" + std::to_string(i) + ": cannot create directory");
	Status s = common::saveRig(tmp_ + "/rig.yaml", rig, error);
	if (!s)
		return s;
	framesCsv_ = "frame,trigger_seq,trigger_ns,background";
	for (int i = 0; i < cameras_; ++i) {
		const std::string c = ",cam" + std::to_string(i);
		framesCsv_ += c + "_ns" + c + "_dropped" + c + "_flags";
	}
	framesCsv_ += "\n";
	truthCsv_ = "frame,joint,x,y,z\n";
	frames_ = background_ = 0;
	return Status::ok();
}

Status RecordingWriter::addFrame(uint64_t triggerSeq, int64_t triggerNs, bool background,
				 const hal::FrameBuffer *const *frames, const uint8_t *const *masks, uint64_t &frameOut,
				 std::string *error)
{
	if (!open_)
		return fail(error, "recording writer: addFrame before begin");
	const uint64_t frame = frames_;
	char name[64];
	snprintf(name, sizeof(name), "%06llu.png", static_cast<unsigned long long>(frame));
	std::string row = std::to_string(frame) + "," + std::to_string(triggerSeq) + "," + std::to_string(triggerNs) +
			  "," + (background ? "1" : "0");
	for (int i = 0; i < cameras_; ++i) {
		const hal::FrameBuffer *f = frames[i];
		if (!f) {
			row += ",-1,1,0";
			continue;
		}
		const bool grey = f->format == hal::PixelFormat::Grey;
		if (!grey && f->format != hal::PixelFormat::Rgb24 && f->format != hal::PixelFormat::Bgr24)
			return fail(error, "recording writer: only Rgb24, Bgr24 and Grey frames can be written");
		const cv::Mat src(static_cast<int>(f->height), static_cast<int>(f->width), grey ? CV_8UC1 : CV_8UC3,
				  const_cast<uint8_t *>(f->data), f->stride);
		const std::string path = tmp_ + "/cam" + std::to_string(i) + "/" + name;
		bool ok;
		if (f->format == hal::PixelFormat::Rgb24) {
			cv::Mat bgr;
			cv::cvtColor(src, bgr, cv::COLOR_RGB2BGR);
			ok = cv::imwrite(path, bgr, kPngParams);
		} else {
			ok = cv::imwrite(path, src, kPngParams);
		}
		if (!ok)
			return fail(error, path + ": cannot write PNG");
		if (masks && masks[i]) {
			const std::string mdir = tmp_ + "/mask" + std::to_string(i);
			std::error_code ec;
			fs::create_directory(mdir, ec);
			const cv::Mat m(static_cast<int>(f->height), static_cast<int>(f->width), CV_8UC1,
					const_cast<uint8_t *>(masks[i]));
			if (!cv::imwrite(mdir + "/" + name, m, kPngParams))
				return fail(error, mdir + "/" + name + ": cannot write PNG");
		}
		row += "," + std::to_string(f->exposureMidNs) + ",0," + std::to_string(f->flags);
	}
	framesCsv_ += row + "\n";
	++frames_;
	background_ += background;
	frameOut = frame;
	return Status::ok();
}

void RecordingWriter::addGroundTruth(uint64_t frame, const char *joint, const double xyzMm[3])
{
	char buf[160];
	snprintf(buf, sizeof(buf), "%llu,%s,%.3f,%.3f,%.3f\n", static_cast<unsigned long long>(frame), joint, xyzMm[0],
		 xyzMm[1], xyzMm[2]);
	truthCsv_ += buf;
}

Status RecordingWriter::finish(const RecordingMeta &meta, std::string *error)
{
	if (!open_)
		return fail(error, "recording writer: finish before begin");
	if (!writeFile(tmp_ + "/frames.csv", framesCsv_))
		return fail(error, tmp_ + "/frames.csv: cannot write");
	if (truthCsv_.find('\n') + 1 < truthCsv_.size() && !writeFile(tmp_ + "/groundtruth.csv", truthCsv_))
		return fail(error, tmp_ + "/groundtruth.csv: cannot write");
	try {
		cv::FileStorage fs(tmp_ + "/recording.yaml", cv::FileStorage::WRITE);
		fs << "format_version" << 1;
		fs << "generator" << meta.generator;
		fs << "seed" << std::to_string(meta.seed);
		fs << "clip" << meta.clip;
		fs << "frame_count" << static_cast<int>(frames_);
		fs << "background_frames" << static_cast<int>(background_);
		fs << "camera_count" << cameras_;
	} catch (const cv::Exception &e) {
		return fail(error, tmp_ + "/recording.yaml: " + e.what());
	}
	std::error_code ec;
	std::string old;
	if (fs::exists(dir_, ec)) {
		if (!overwrite_)
			return fail(error, dir_ + ": appeared while writing; not replacing it");
		old = dir_ + ".old-" + std::to_string(getpid());
		fs::rename(dir_, old, ec);
		if (ec)
			return fail(error, dir_ + ": cannot move the old recording aside: " + ec.message());
	}
	fs::rename(tmp_, dir_, ec);
	if (ec)
		return fail(error, dir_ + ": cannot rename " + tmp_ + " into place: " + ec.message());
	open_ = false;
	if (!old.empty())
		fs::remove_all(old, ec);
	return Status::ok();
}

Status capture(hal::Trigger &trigger, hal::Camera *const *cameras, int n, hal::Clock &clock,
	       const CaptureOptions &options, RecordingWriter &writer, CaptureHook *hook, CaptureStats &stats,
	       std::string *error)
{
	constexpr int kMax = common::Rig::kMaxCameras;
	if (n < 1 || n > kMax)
		return fail(error, "capture: 1..8 cameras");
	stats = CaptureStats{};
	stats.dropped.assign(static_cast<size_t>(n), 0);
	stats.late.assign(static_cast<size_t>(n), 0);
	stats.errors.assign(static_cast<size_t>(n), 0);
	hal::FrameBuffer held[kMax];
	bool haveHeld[kMax] = {};
	for (;;) {
		hal::TriggerEdge edge;
		Status s = trigger.waitEdge(edge, options.edgeTimeoutNs);
		if (!s)
			break; // no more edges (timeout or end of a replay)
		if (options.slots && edge.seq >= options.slots)
			break;
		hal::FrameBuffer got[kMax];
		const hal::FrameBuffer *ptr[kMax] = {};
		for (int i = 0; i < n; ++i) {
			if (haveHeld[i] && held[i].triggerSeq == edge.seq) {
				got[i] = held[i];
				haveHeld[i] = false;
				ptr[i] = &got[i];
				continue;
			}
			if (haveHeld[i])
				continue; // held frame is for a later edge: this camera missed this one
			const int64_t deadline = edge.timestampNs + options.frameWaitNs;
			for (;;) {
				const int64_t left = deadline - clock.nowNs();
				hal::FrameBuffer f;
				Status d = cameras[i]->dequeue(f, left > 0 ? left : 0);
				if (!d) {
					if (d.code() != -EAGAIN && d.code() != -ENODATA)
						++stats.errors[static_cast<size_t>(i)];
					break;
				}
				if (f.triggerSeq < edge.seq) { // stale: its edge is gone
					cameras[i]->release(f);
					continue;
				}
				if (f.triggerSeq > edge.seq) { // early: keep for its own edge
					held[i] = f;
					haveHeld[i] = true;
					break;
				}
				if (f.dequeueNs > edge.timestampNs + options.lateAfterNs) {
					f.flags |= hal::kFrameLate;
					++stats.late[static_cast<size_t>(i)];
				}
				got[i] = f;
				ptr[i] = &got[i];
				break;
			}
			if (!ptr[i])
				++stats.dropped[static_cast<size_t>(i)];
		}
		const bool background = edge.seq < options.backgroundSlots;
		const uint8_t *masks[kMax] = {};
		if (hook)
			hook->masksFor(ptr, n, masks);
		uint64_t frame = 0;
		Status w = writer.addFrame(edge.seq, edge.timestampNs, background, ptr, masks, frame, error);
		for (int i = 0; i < n; ++i)
			if (ptr[i])
				cameras[i]->release(*ptr[i]);
		if (!w)
			return w;
		++stats.rows;
		if (hook && !hook->onRow(frame, edge.seq, background, writer))
			return fail(error, "capture: aborted by the caller");
		if (options.slots && edge.seq + 1 >= options.slots)
			break;
	}
	for (int i = 0; i < n; ++i)
		if (haveHeld[i])
			cameras[i]->release(held[i]);
	return Status::ok();
}

} // namespace pirouette::replay
