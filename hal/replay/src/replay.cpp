// SPDX-License-Identifier: Apache-2.0
#include "pirouette/replay/replay.h"

#include <cerrno>
#include <cstring>
#include <ctime>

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

void ReplayTrigger::onStart() { session_->ensureOrigin(); }

Status ReplayTrigger::nextEdge(hal::TriggerEdge &out, int64_t timeoutNs)
{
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
	allocateBuffers();
	if (Status s = png_.init(static_cast<int>(config.width), static_cast<int>(config.height)); !s)
		return s;
	decoded_.assign(static_cast<size_t>(config.width) * config.height * 3, 0);
	path_.assign(session_->rec_.dir().size() + 64, 0);
	state_ = hal::CameraState::Configured;
	return Status::ok();
}

hal::CameraState ReplayCamera::onStart()
{
	session_->ensureOrigin();
	return hal::CameraState::Streaming;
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
	const int free = buffers_.firstFree();
	if (free < 0)
		return Status::error(-ENOBUFS, "replay camera: all buffers lent out");
	int channels = 0;
	Status ds = session_->rec_.imagePath(index_, r.frame, path_.data(), path_.size())
			    ? png_.read(path_.data(), decoded_.data(), decoded_.size(), channels, nullptr)
			    : Status::error(-ENAMETOOLONG, "path too long");
	if (!ds) {
		// The error path may allocate: the reason, once more with its text.
		std::string why;
		if (ds.code() != -ENAMETOOLONG)
			(void)png_.read(path_.data(), decoded_.data(), decoded_.size(), channels, &why);
		else
			why = session_->rec_.imagePath(index_, r.frame) + ": path too long";
		PLOG(Camera, Error, "replay: %s", why.c_str());
		++cursor_;
		if (badImages_++ == 0)
			firstError_ = why;
		return Status::error(-EIO, "replay camera: missing or bad PNG");
	}
	++goodImages_;
	const bool grey = config_.format == hal::PixelFormat::Grey;
	const size_t pixels = static_cast<size_t>(config_.width) * config_.height;
	uint8_t *dst = buffers_.data(free);
	const uint8_t *src = decoded_.data();
	if (channels == 1) {
		if (grey)
			memcpy(dst, src, pixels);
		else
			for (size_t p = 0; p < pixels; ++p)
				dst[3 * p] = dst[3 * p + 1] = dst[3 * p + 2] = src[p];
	} else if (grey) {
		rgbToGrey(src, dst, pixels);
	} else if (config_.format == hal::PixelFormat::Rgb24) {
		memcpy(dst, src, pixels * 3);
	} else {
		for (size_t p = 0; p < pixels; ++p) {
			dst[3 * p] = src[3 * p + 2];
			dst[3 * p + 1] = src[3 * p + 1];
			dst[3 * p + 2] = src[3 * p];
		}
	}
	buffers_.setUse(free, hal::BufferPool::Use::Lent);
	out = describe(free);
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

} // namespace pirouette::replay
