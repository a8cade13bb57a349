// SPDX-License-Identifier: Apache-2.0
#include "pirouette/replay/replay.h"

#include <cerrno>
#include <ctime>

#include <opencv2/imgproc.hpp>

#include "pirouette/common/log.h"
#include "pirouette/replay/image_file.h"

namespace pirouette::replay {

ReplaySession::ReplaySession(const Recording &recording, hal::Clock &clock, Timing timing)
	: rec_(recording), clock_(clock), timing_(timing)
{
	trigger_.session_ = this;
	for (int i = 0; i < recording.cameraCount(); ++i) {
		auto c = std::make_unique<ReplayCamera>();
		c->session_ = this;
		c->index_ = i;
		c->name_ = recording.rig().cameras[static_cast<size_t>(i)].name;
		cameras_.push_back(std::move(c));
	}
	rec0_ = recording.rows().empty() ? 0 : recording.rows().front().triggerNs;
}

void ReplaySession::ensureOrigin()
{
	if (haveOrigin_)
		return;
	origin_ = clock_.nowNs();
	haveOrigin_ = true;
}

bool ReplaySession::waitUntil(int64_t t, int64_t timeoutNs)
{
	if (timing_ == Timing::AsFastAsPossible || t <= clock_.nowNs())
		return true;
	return hal::sleepTowards(clock_, t, hal::deadlineAfter(clock_, timeoutNs));
}

Status ReplayTrigger::configure(const hal::TriggerConfig &) { return Status::ok(); }

Status ReplayTrigger::start()
{
	session_->ensureOrigin();
	running_ = true;
	return Status::ok();
}

Status ReplayTrigger::stop()
{
	running_ = false;
	return Status::ok();
}

Status ReplayTrigger::waitEdge(hal::TriggerEdge &out, int64_t timeoutNs)
{
	if (!running_)
		return Status::error(-EINVAL, "replay trigger: not started");
	const auto &rows = session_->rec_.rows();
	if (cursor_ >= rows.size())
		return Status::error(-ENODATA, "replay trigger: end of recording");
	const RecordingRow &r = rows[cursor_];
	const int64_t t = session_->mapNs(r.triggerNs);
	if (!session_->waitUntil(t, timeoutNs))
		return Status::error(-EAGAIN, "replay trigger: timeout");
	out.seq = r.triggerSeq;
	out.timestampNs = t;
	++cursor_;
	return Status::ok();
}

Status ReplayCamera::configure(const hal::CameraConfig &config)
{
	const auto &cal = session_->rec_.rig().cameras[static_cast<size_t>(index_)];
	if (Status s = checkConfigure(config, cal.imageWidth, cal.imageHeight); !s)
		return s;
	config_ = config;
	const size_t ch = config.format == hal::PixelFormat::Grey ? 1 : 3;
	slots_.assign(config.bufferCount, Slot{});
	for (Slot &s : slots_)
		s.pixels.assign(static_cast<size_t>(config.width) * config.height * ch, 0);
	state_ = hal::CameraState::Configured;
	return Status::ok();
}

hal::CameraState ReplayCamera::onStart()
{
	session_->ensureOrigin();
	return hal::CameraState::Streaming;
}

void ReplayCamera::onStop()
{
	for (Slot &s : slots_)
		s.lent = false;
}

Status ReplayCamera::dequeue(hal::FrameBuffer &out, int64_t timeoutNs)
{
	if (state_ != hal::CameraState::Streaming)
		return Status::error(-EINVAL, "replay camera: dequeue while not streaming");
	const auto &rows = session_->rec_.rows();
	const size_t i = static_cast<size_t>(index_);
	while (cursor_ < rows.size() && rows[cursor_].dropped[i]) {
		gap_ = true;
		++sequence_;
		++cursor_;
	}
	if (cursor_ >= rows.size())
		return Status::error(-ENODATA, "replay camera: end of recording");
	const RecordingRow &r = rows[cursor_];
	const int64_t t = session_->mapNs(r.camNs[i]);
	if (!session_->waitUntil(t, timeoutNs))
		return Status::error(-EAGAIN, "replay camera: timeout");
	int free = -1;
	for (size_t k = 0; k < slots_.size(); ++k)
		if (!slots_[k].lent) {
			free = static_cast<int>(k);
			break;
		}
	if (free < 0)
		return Status::error(-ENOBUFS, "replay camera: all buffers lent out");
	const std::string path = session_->rec_.imagePath(index_, r.frame);
	cv::Mat img;
	std::string why;
	if (!readImage(path, static_cast<int>(config_.width), static_cast<int>(config_.height), img, &why)) {
		PLOG(Camera, Error, "replay: %s", why.c_str());
		++cursor_;
		if (badImages_++ == 0)
			firstError_ = why;
		return Status::error(-EIO, "replay camera: missing or bad PNG");
	}
	++goodImages_;
	Slot &slot = slots_[static_cast<size_t>(free)];
	const bool grey = config_.format == hal::PixelFormat::Grey;
	cv::Mat dst(static_cast<int>(config_.height), static_cast<int>(config_.width), grey ? CV_8UC1 : CV_8UC3,
		    slot.pixels.data());
	if (img.channels() == 1) {
		if (grey)
			img.copyTo(dst);
		else
			cv::cvtColor(img, dst, cv::COLOR_GRAY2RGB);
	} else if (grey) {
		cv::cvtColor(img, dst, cv::COLOR_BGR2GRAY);
	} else if (config_.format == hal::PixelFormat::Rgb24) {
		cv::cvtColor(img, dst, cv::COLOR_BGR2RGB);
	} else {
		img.copyTo(dst);
	}
	slot.lent = true;
	out = hal::FrameBuffer{};
	out.data = slot.pixels.data();
	out.bytes = slot.pixels.size();
	out.width = config_.width;
	out.height = config_.height;
	out.stride = config_.width * (grey ? 1 : 3);
	out.format = config_.format;
	out.camera = static_cast<uint32_t>(index_);
	out.bufferIndex = static_cast<uint32_t>(free);
	out.sequence = sequence_++;
	out.triggerSeq = r.triggerSeq;
	out.exposureMidNs = t;
	out.dequeueNs = session_->clock_.nowNs();
	out.flags = r.flags[i] | (gap_ ? static_cast<uint32_t>(hal::kFrameGapBefore) : 0u);
	gap_ = false;
	lastRow_ = cursor_;
	++cursor_;
	return Status::ok();
}

Status ReplayCamera::release(const hal::FrameBuffer &frame)
{
	if (frame.bufferIndex >= slots_.size() || !slots_[frame.bufferIndex].lent)
		return Status::error(-EINVAL, "replay camera: release of a buffer not lent out");
	slots_[frame.bufferIndex].lent = false;
	return Status::ok();
}

} // namespace pirouette::replay
