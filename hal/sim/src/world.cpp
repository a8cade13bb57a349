// SPDX-License-Identifier: Apache-2.0
#include "pirouette/sim/world.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "pirouette/common/log.h"
#include "pirouette/sim/random.h"

namespace pirouette::sim {
namespace {

// Random streams (see random.h): one per kind of decision.
enum Stream : uint64_t {
	kStreamDrop = 1,
	kStreamJitter = 2,
	kStreamNoise = 3,
	kStreamLate = 4,
	kStreamMiss = 6,
};

bool listed(const std::vector<uint64_t> &sorted, uint64_t k)
{
	return std::binary_search(sorted.begin(), sorted.end(), k);
}

} // namespace

// ---- SimTrigger ----

Status SimTrigger::onConfigure(const hal::TriggerConfig &config)
{
	if (!world_)
		return Status::error(-ENODEV, "sim trigger: not part of a world");
	if (config.rateNum == 0 || config.rateDen == 0)
		return Status::error(-EINVAL, "sim trigger: rate must be > 0");
	const double rate = static_cast<double>(config.rateNum) / config.rateDen;
	if (std::fabs(rate - world_->rig().frameRateHz) > 1e-6 * world_->rig().frameRateHz)
		return Status::error(-EINVAL, "sim trigger: rate must equal the rig's frame_rate");
	return Status::ok();
}

// The slots that passed while stopped produce no edges.
void SimTrigger::onStart()
{
	world_->pump();
	head_ = count_ = 0;
}

void SimTrigger::onStop() { head_ = count_ = 0; }

Status SimTrigger::nextEdge(hal::TriggerEdge &out, int64_t timeoutNs)
{
	SimClock &clock = world_->clock();
	world_->pump();
	const int64_t deadline = hal::deadlineAfter(clock, timeoutNs);
	for (;;) {
		if (count_ > 0) {
			out = ring_[static_cast<size_t>(head_)];
			head_ = (head_ + 1) % kRing;
			--count_;
			return Status::ok();
		}
		if (!hal::sleepTowards(clock, world_->slotTimeNs(world_->nextSlot()), deadline) && count_ == 0)
			return Status::error(-EAGAIN, "sim trigger: timeout");
	}
}

// ---- SimCamera ----

Status SimCamera::open()
{
	if (state_ != hal::CameraState::Closed)
		return Status::error(-EBUSY, "sim camera: already open");
	state_ = hal::CameraState::Opened;
	return Status::ok();
}

Status SimCamera::configure(const hal::CameraConfig &config)
{
	if (Status s = checkConfigure(config, renderer_.width(), renderer_.height()); !s)
		return s;
	const double rate = static_cast<double>(config.fpsNum) / std::max<uint32_t>(config.fpsDen, 1);
	if (std::fabs(rate - world_->rig().frameRateHz) > 1e-6 * world_->rig().frameRateHz)
		return Status::error(-EINVAL, "sim camera: fps must equal the rig's frame_rate");
	config_ = config;
	const size_t px = static_cast<size_t>(config.width) * config.height;
	allocateBuffers();
	slots_.assign(config.bufferCount, Slot{});
	for (Slot &slot : slots_)
		slot.mask.assign(px, 0);
	rgbScratch_.assign(px * 3, 0);
	queue_.assign(config.bufferCount, -1);
	qHead_ = qCount_ = 0;
	state_ = hal::CameraState::Configured;
	return Status::ok();
}

hal::CameraState SimCamera::onStart()
{
	world_->pump();
	buffers_.freeAll();
	qHead_ = qCount_ = 0;
	return dead_ ? hal::CameraState::Recovering : hal::CameraState::Streaming;
}

void SimCamera::onStop() { flushQueue(); }

void SimCamera::flushQueue()
{
	while (qCount_ > 0) {
		buffers_.setUse(queue_[qHead_], hal::BufferPool::Use::Free);
		qHead_ = (qHead_ + 1) % queue_.size();
		--qCount_;
	}
}

int64_t SimCamera::nextReadyNs() const
{
	if (qCount_ == 0)
		return std::numeric_limits<int64_t>::max();
	return slots_[static_cast<size_t>(queue_[qHead_])].readyNs;
}

Status SimCamera::dequeue(hal::FrameBuffer &out, int64_t timeoutNs)
{
	if (state_ != hal::CameraState::Streaming && state_ != hal::CameraState::Recovering)
		return Status::error(-EINVAL, "sim camera: dequeue while not streaming");
	SimClock &clock = world_->clock();
	world_->pump();
	const int64_t deadline = hal::deadlineAfter(clock, timeoutNs);
	for (;;) {
		if (qCount_ > 0 && nextReadyNs() <= clock.nowNs()) {
			const int s = queue_[qHead_];
			qHead_ = (qHead_ + 1) % queue_.size();
			--qCount_;
			buffers_.setUse(s, hal::BufferPool::Use::Lent);
			out = slots_[static_cast<size_t>(s)].frame;
			out.dequeueNs = clock.nowNs();
			++counters_.delivered;
			return Status::ok();
		}
		if (dead_ && qCount_ == 0)
			return Status::error(-ENODEV, "sim camera: device gone (recovering)");
		const int64_t t = std::min(nextReadyNs(), world_->slotTimeNs(world_->nextSlot()));
		if (!hal::sleepTowards(clock, t, deadline) && !(qCount_ > 0 && nextReadyNs() <= clock.nowNs()))
			return Status::error(-EAGAIN, "sim camera: timeout");
	}
}

const uint8_t *SimCamera::maskOf(const hal::FrameBuffer &frame) const
{
	if (!world_->renderMasks() || frame.bufferIndex >= slots_.size())
		return nullptr;
	return slots_[frame.bufferIndex].mask.data();
}

void SimCamera::expose(uint64_t k, int64_t slotNs, const Scene &scene, const ShadowMap *shadow, bool background,
		       bool occluder)
{
	const SimConfig &cfg = world_->config_;
	const CameraSimConfig &cc = cfg.cameras[static_cast<size_t>(index_)];
	++counters_.exposed;
	const uint64_t seq = sequence_++;
	const uint64_t cam = static_cast<uint64_t>(index_);
	if (listed(cc.dropFrames, k) ||
	    (cc.dropProbability > 0 && hashUniform(cfg.seed, kStreamDrop, cam, k) < cc.dropProbability)) {
		++counters_.dropped;
		gapPending_ = true;
		return;
	}
	const int free = buffers_.firstFree();
	if (free < 0) {
		// All buffers queued or lent: the sensor has nowhere to write (V4L2 drops too).
		++counters_.overflow;
		gapPending_ = true;
		return;
	}
	Slot &slot = slots_[static_cast<size_t>(free)];
	double gain = 1.0;
	bool jump = false;
	for (const ExposureJump &j : cc.exposureJumps)
		if (j.frame <= k) {
			gain = j.gain;
			jump = j.gain != 1.0;
		}
	if (cfg.illuminationDrift != 0.0) {
		const double ts = static_cast<double>(slotNs - SimWorld::kFirstSlotNs) * 1e-9;
		gain *= 1.0 + cfg.illuminationDrift * std::sin(2.0 * M_PI * ts / cfg.driftPeriodS + 1.3 * index_);
	}
	double sigma = cc.noiseSigma >= 0 ? cc.noiseSigma : cfg.noiseSigma;
	if (cc.noiseBurst.contains(k))
		sigma *= cc.noiseBurstFactor;
	uint8_t *mask = world_->renderMasks() ? slot.mask.data() : nullptr;
	const bool direct = config_.format != hal::PixelFormat::Grey;
	uint8_t *rgb = direct ? buffers_.data(free) : rgbScratch_.data();
	renderer_.render(scene, rgb, mask, static_cast<float>(gain), static_cast<float>(sigma),
			 hashKey(cfg.seed, kStreamNoise, cam, k), shadow);
	const size_t px = static_cast<size_t>(config_.width) * config_.height;
	if (config_.format == hal::PixelFormat::Bgr24) {
		for (size_t i = 0; i < px; ++i)
			std::swap(rgb[3 * i], rgb[3 * i + 2]);
	} else if (config_.format == hal::PixelFormat::Grey) {
		uint8_t *g = buffers_.data(free);
		for (size_t i = 0; i < px; ++i)
			g[i] = static_cast<uint8_t>((77 * rgb[3 * i] + 150 * rgb[3 * i + 1] + 29 * rgb[3 * i + 2]) >>
						    8);
	}
	const double jitter = cc.jitterUs > 0 ? hashGaussian(cfg.seed, kStreamJitter, cam, k) * cc.jitterUs * 1e3 : 0.0;
	const int64_t startNs = slotNs + static_cast<int64_t>(std::llround(cc.offsetUs * 1e3 + jitter));
	const int64_t exposureNs = static_cast<int64_t>(std::llround(cc.exposureMs * 1e6));
	int64_t ready = startNs + exposureNs + static_cast<int64_t>(std::llround(cc.readoutMs * 1e6));
	if (listed(cc.lateFrames, k) ||
	    (cc.lateProbability > 0 && hashUniform(cfg.seed, kStreamLate, cam, k) < cc.lateProbability)) {
		ready += static_cast<int64_t>(std::llround(cc.lateMs * 1e6));
		++counters_.late;
	}
	hal::FrameBuffer &f = slot.frame;
	f = describe(free);
	f.sequence = seq;
	f.triggerSeq = k;
	f.exposureMidNs = startNs + exposureNs / 2;
	f.dequeueNs = 0;
	f.flags = hal::kFrameOk;
	if (gapPending_)
		f.flags |= hal::kFrameGapBefore;
	if (jump)
		f.flags |= kSimExposureJump;
	if (occluder)
		f.flags |= kSimOccluder;
	if (background)
		f.flags |= kSimBackground;
	gapPending_ = false;
	slot.readyNs = ready;
	buffers_.setUse(free, hal::BufferPool::Use::Queued);
	queue_[(qHead_ + qCount_) % queue_.size()] = free;
	++qCount_;
}

// ---- SimWorld ----

SimWorld::SimWorld() { clock_.setListener(this); }
SimWorld::~SimWorld() = default;

Status SimWorld::init(const common::Rig &rig, const SimConfig &config, SceneSource *source, const RenderParams &render)
{
	std::string err;
	Status s = common::validateRig(rig, "sim world rig", &err);
	if (!s)
		return s;
	rig_ = rig;
	config_ = config;
	config_.cameras.resize(rig.cameras.size());
	source_ = source;
	trigger_.world_ = this;
	RenderParams rp = render;
	rp.shadows = render.shadows && config.shadows;
	rp.shadowStrength = static_cast<float>(config.shadowStrength);
	shadows_ = rp.shadows;
	shadow_.darkening.assign(ShadowMap::kCells * ShadowMap::kCells, 0.f);
	cameras_.clear();
	for (int i = 0; i < rig.cameraCount(); ++i) {
		auto cam = std::make_unique<SimCamera>();
		cam->world_ = this;
		cam->index_ = i;
		cam->name_ = rig.cameras[static_cast<size_t>(i)].name;
		if (!cam->renderer_.init(rig.cameras[static_cast<size_t>(i)], rp))
			return Status::error(-EINVAL, "sim world: renderer init failed");
		if (Status opened = cam->open(); !opened)
			return opened;
		cameras_.push_back(std::move(cam));
	}
	nextSlot_ = 0;
	PLOG(Sim, Info, "sim world: %d cameras, %.3f Hz, seed %llu", rig.cameraCount(), rig.frameRateHz,
	     static_cast<unsigned long long>(config.seed));
	return Status::ok();
}

bool SimWorld::pulseMissed(uint64_t k) const
{
	return listed(config_.missedPulses, k) ||
	       (config_.missProbability > 0 && hashUniform(config_.seed, kStreamMiss, k) < config_.missProbability);
}

void SimWorld::pump()
{
	if (pumping_)
		return;
	pumping_ = true;
	while (slotTimeNs(nextSlot_) <= clock_.nowNs())
		processSlot(nextSlot_++);
	pumping_ = false;
}

void SimWorld::processSlot(uint64_t k)
{
	const int64_t t = slotTimeNs(k);
	const bool missed = pulseMissed(k);
	if (trigger_.running()) {
		if (missed) {
			++trigger_.missed_;
		} else {
			if (trigger_.count_ == SimTrigger::kRing) {
				trigger_.head_ = (trigger_.head_ + 1) % SimTrigger::kRing;
				--trigger_.count_;
				++trigger_.overflows_;
			}
			trigger_.ring_[static_cast<size_t>((trigger_.head_ + trigger_.count_) % SimTrigger::kRing)] = {
				k, t
			};
			++trigger_.count_;
		}
	}
	const bool background = k < static_cast<uint64_t>(std::max(config_.backgroundFrames, 0));
	bool sceneBuilt = false;
	bool occluder = false;
	for (auto &camPtr : cameras_) {
		SimCamera &cam = *camPtr;
		const bool streaming =
			cam.state_ == hal::CameraState::Streaming || cam.state_ == hal::CameraState::Recovering;
		if (!streaming)
			continue;
		const CameraSimConfig &cc = config_.cameras[static_cast<size_t>(cam.index_)];
		if (cc.dead.contains(k)) {
			if (!cam.dead_) {
				PLOG(Sim, Info, "sim: %s dies at slot %llu", cam.name(),
				     static_cast<unsigned long long>(k));
				cam.dead_ = true;
				cam.state_ = hal::CameraState::Recovering;
				cam.flushQueue();
			}
			++cam.counters_.deadSlots;
			continue;
		}
		if (cam.dead_) {
			PLOG(Sim, Info, "sim: %s back at slot %llu", cam.name(), static_cast<unsigned long long>(k));
			cam.dead_ = false;
			cam.state_ = hal::CameraState::Streaming;
			cam.gapPending_ = true;
		}
		const bool exposes =
			cam.config_.trigger == hal::TriggerMode::FreeRun || (trigger_.running() && !missed);
		if (!exposes)
			continue;
		if (!sceneBuilt) {
			scene_.clear();
			if (source_)
				source_->sceneAt(k, t, background, scene_);
			const OccluderConfig &oc = config_.occluder;
			if (oc.active.contains(k)) {
				const float dt = static_cast<float>(k - static_cast<uint64_t>(oc.active.from)) /
						 static_cast<float>(rig_.frameRateHz);
				float a[3], b[3];
				for (int i = 0; i < 3; ++i) {
					a[i] = oc.a[i] + oc.velocityMmS[i] * dt;
					b[i] = oc.b[i] + oc.velocityMmS[i] * dt;
				}
				scene_.add(
					Primitive::capsule(a, b, oc.radiusMm, oc.rgb, Primitive::kOccluderPart, false));
				occluder = true;
			}
			if (shadows_ && scene_.count > 0)
				shadow_.build(scene_, static_cast<float>(config_.shadowStrength));
			lastSceneSlot_ = k;
			sceneBuilt = true;
		}
		cam.expose(k, t, scene_, shadows_ ? &shadow_ : nullptr, background, occluder);
	}
}

} // namespace pirouette::sim
