// SPDX-License-Identifier: Apache-2.0
#include "pirouette/replay/writer.h"

#include <unistd.h>

#include <algorithm>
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
	if (error) // the caller reports it (once)
		*error = msg;
	else
		PLOG(Camera, Error, "%s", msg.c_str());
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
	constexpr int kOpen = 16; // edges whose frames may still come in
	if (n < 1 || n > kMax)
		return fail(error, "capture: 1..8 cameras");
	stats = CaptureStats{};
	stats.dropped.assign(static_cast<size_t>(n), 0);
	stats.late.assign(static_cast<size_t>(n), 0);
	stats.errors.assign(static_cast<size_t>(n), 0);
	// Rows stay open until every camera delivered or gave up, or frameWaitNs
	// passed; frames are routed to their row by trigger sequence, so a camera
	// that is slow for one edge does not delay (or make late) the others.
	struct Row {
		hal::TriggerEdge edge;
		hal::FrameBuffer got[kMax];
		bool have[kMax];
		bool gone[kMax];
	};
	Row rows[kOpen];
	int head = 0, count = 0;
	bool edgesDone = false;
	auto release = [&](Row &r) {
		for (int i = 0; i < n; ++i)
			if (r.have[i] && !cameras[i]->release(r.got[i]))
				++stats.errors[static_cast<size_t>(i)];
	};
	for (;;) {
		// New edges.
		while (!edgesDone && count < kOpen) {
			hal::TriggerEdge e;
			const Status s = trigger.waitEdge(e, count == 0 ? options.edgeTimeoutNs : 0);
			if (!s) {
				if (count == 0)
					edgesDone = true; // nothing pending and no edge: the stream ended
				break;
			}
			if (options.slots && e.seq >= options.slots) {
				edgesDone = true;
				break;
			}
			Row &r = rows[(head + count) % kOpen];
			r.edge = e;
			for (int i = 0; i < n; ++i)
				r.have[i] = r.gone[i] = false;
			++count;
			if (options.slots && e.seq + 1 >= options.slots)
				edgesDone = true;
		}
		if (count == 0)
			break;
		// Frames.
		bool progressed = false;
		for (int i = 0; i < n; ++i) {
			for (;;) {
				hal::FrameBuffer f;
				const Status d = cameras[i]->dequeue(f, 0);
				if (!d) {
					if (d.code() != -EAGAIN) {
						if (d.code() != -ENODATA && d.code() != -ENODEV)
							++stats.errors[static_cast<size_t>(i)];
						for (int k = 0; k < count; ++k) // gone for the edges seen so far
							rows[(head + k) % kOpen].gone[i] = true;
					}
					break;
				}
				progressed = true;
				Row *dst = nullptr;
				for (int k = 0; k < count; ++k) {
					Row &r = rows[(head + k) % kOpen];
					if (r.edge.seq == f.triggerSeq && !r.have[i] && !r.gone[i])
						dst = &r;
				}
				if (!dst) { // stale (its row was closed) or unknown
					if (!cameras[i]->release(f))
						++stats.errors[static_cast<size_t>(i)];
					continue;
				}
				if (f.dequeueNs > dst->edge.timestampNs + options.lateAfterNs) {
					f.flags |= hal::kFrameLate;
					++stats.late[static_cast<size_t>(i)];
				}
				dst->got[i] = f;
				dst->have[i] = true;
			}
		}
		// Close finished rows, in order.
		while (count > 0) {
			Row &r = rows[head];
			bool complete = true;
			for (int i = 0; i < n; ++i)
				complete = complete && (r.have[i] || r.gone[i]);
			if (!complete && clock.nowNs() < r.edge.timestampNs + options.frameWaitNs)
				break;
			const hal::FrameBuffer *ptr[kMax] = {};
			for (int i = 0; i < n; ++i) {
				if (r.have[i])
					ptr[i] = &r.got[i];
				else
					++stats.dropped[static_cast<size_t>(i)];
			}
			const bool background = r.edge.seq < options.backgroundSlots;
			const uint8_t *masks[kMax] = {};
			if (hook)
				hook->masksFor(ptr, n, masks);
			uint64_t frame = 0;
			const Status w =
				writer.addFrame(r.edge.seq, r.edge.timestampNs, background, ptr, masks, frame, error);
			release(r);
			head = (head + 1) % kOpen;
			--count;
			progressed = true;
			if (!w) {
				for (int k = 0; k < count; ++k)
					release(rows[(head + k) % kOpen]);
				return w;
			}
			++stats.rows;
			if (hook && !hook->onRow(frame, r.edge.seq, background, writer)) {
				for (int k = 0; k < count; ++k)
					release(rows[(head + k) % kOpen]);
				return fail(error, "capture: aborted by the caller");
			}
		}
		if (!progressed && count > 0) {
			const int64_t now = clock.nowNs();
			clock.sleepUntilNs(
				std::min(now + options.pollNs, rows[head].edge.timestampNs + options.frameWaitNs));
		}
	}
	return Status::ok();
}

} // namespace pirouette::replay
