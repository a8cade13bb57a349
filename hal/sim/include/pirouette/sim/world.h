// SPDX-License-Identifier: Apache-2.0
#pragma once

// The simulated rig: one SimWorld owns virtual time (SimClock), the trigger
// pulse train (SimTrigger) and N cameras (SimCamera), all behind the HAL
// interfaces, plus the renderer and the fault injector.
//
// Single-threaded and lazy: nothing runs in the background. Whenever a HAL
// call waits (Trigger::waitEdge, Camera::dequeue, Clock::sleepUntilNs), the
// world advances virtual time to the next event and processes every trigger
// slot whose time has come: slot k fires at kFirstSlotNs + k / rate; the
// scene for slot k is asked from the SceneSource once and rendered into a
// free buffer of every camera that exposes. So a test can run a minute of rig
// time in a second, and every result depends only on the seed.

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "pirouette/common/rig.h"
#include "pirouette/hal/camera.h"
#include "pirouette/hal/clock.h"
#include "pirouette/hal/trigger.h"
#include "pirouette/hal/virtual_camera.h"
#include "pirouette/hal/virtual_clock.h"
#include "pirouette/hal/virtual_trigger.h"
#include "pirouette/sim/config.h"
#include "pirouette/sim/renderer.h"
#include "pirouette/sim/scene.h"

namespace pirouette::sim {

// Simulator-only FrameBuffer::flags bits (above the HAL's).
enum SimFrameFlags : uint32_t {
	kSimExposureJump = 1u << 8, // an exposure jump is in effect on this frame
	kSimOccluder = 1u << 9,     // the occluder was in the scene
	kSimBackground = 1u << 10,  // empty-scene frame (no subject)
};

class SimWorld;

// The world's virtual time: hal::VirtualClock, with the world listening so
// that every move of time (a sleep or advanceNs) lets it catch up.
using SimClock = hal::VirtualClock;

// What is in front of the cameras at a trigger slot. Called once per slot in
// slot order, from inside HAL calls; fills `scene` (already cleared) with the
// subject's primitives. `background` is true for the empty-scene slots at the
// start (then the source should normally add nothing).
class SceneSource
{
public:
	virtual ~SceneSource() = default;
	virtual void sceneAt(uint64_t slot, int64_t slotNs, bool background, Scene &scene) = 0;
};

// The pulse train of the world's trigger slots. configure() needs the rig's
// frame rate; edges of slots that pass while nobody waits queue up (64,
// then the oldest is dropped: overflows()).
class SimTrigger : public hal::VirtualTrigger
{
public:
	uint64_t missedPulses() const { return missed_; }
	uint64_t skippedSlots() const override { return missed_; }
	uint64_t overflows() const { return overflows_; }

private:
	friend class SimWorld;
	static constexpr int kRing = 64;
	Status onConfigure(const hal::TriggerConfig &config) override;
	void onStart() override;
	void onStop() override;
	Status nextEdge(hal::TriggerEdge &out, int64_t timeoutNs) override;
	SimWorld *world_ = nullptr;
	std::array<hal::TriggerEdge, kRing> ring_{};
	int head_ = 0, count_ = 0;
	uint64_t missed_ = 0, overflows_ = 0;
};

class SimCamera : public hal::VirtualCamera
{
public:
	SimCamera() : VirtualCamera(hal::CameraState::Closed) {}
	Status configure(const hal::CameraConfig &config) override;
	Status dequeue(hal::FrameBuffer &out, int64_t timeoutNs) override;

	// Opens the (virtual) device: Closed -> Opened. SimWorld::init opens all.
	Status open();
	// The true subject mask (255 = subject visible) of a dequeued frame, when
	// the world renders masks (SimWorld::setRenderMasks); else nullptr.
	const uint8_t *maskOf(const hal::FrameBuffer &frame) const;

	struct Counters {
		uint64_t exposed = 0, delivered = 0, dropped = 0, late = 0, overflow = 0, deadSlots = 0;
	};
	const Counters &counters() const { return counters_; }

private:
	friend class SimWorld;
	// What the simulator keeps beside each buffer of buffers_ (same index).
	struct Slot {
		std::vector<uint8_t> mask;
		hal::FrameBuffer frame; // as exposed, handed out by dequeue()
		int64_t readyNs = 0;    // when the readout completes
	};
	void expose(uint64_t slot, int64_t slotNs, const Scene &scene, const ShadowMap *shadow, bool background,
		    bool occluder);
	hal::CameraState onStart() override;
	void onStop() override;
	void flushQueue();
	int64_t nextReadyNs() const;

	SimWorld *world_ = nullptr;
	CameraRenderer renderer_;
	std::vector<Slot> slots_;
	std::vector<uint8_t> rgbScratch_;
	std::vector<int> queue_; // FIFO of slot indices, capacity = bufferCount
	size_t qHead_ = 0, qCount_ = 0;
	uint64_t sequence_ = 0;
	bool gapPending_ = false;
	bool dead_ = false;
	Counters counters_;
};

class SimWorld final : private hal::VirtualClock::Listener
{
public:
	static constexpr int64_t kFirstSlotNs = hal::kVirtualRigStartNs; // slot 0 fires at 1 s

	SimWorld();
	~SimWorld();
	SimWorld(const SimWorld &) = delete;
	SimWorld &operator=(const SimWorld &) = delete;

	// Allocates everything (renderers, buffers). `source` may be null (empty
	// scene); it must outlive the world.
	Status init(const common::Rig &rig, const SimConfig &config, SceneSource *source,
		    const RenderParams &render = RenderParams());

	SimClock &clock() { return clock_; }
	SimTrigger &trigger() { return trigger_; }
	SimCamera &camera(int i) { return *cameras_[static_cast<size_t>(i)]; }
	int cameraCount() const { return static_cast<int>(cameras_.size()); }
	const common::Rig &rig() const { return rig_; }
	const SimConfig &config() const { return config_; }

	// Render true subject masks alongside the images (for tests and `sim render --masks`).
	void setRenderMasks(bool on) { renderMasks_ = on; }
	bool renderMasks() const { return renderMasks_; }

	int64_t slotTimeNs(uint64_t k) const { return kFirstSlotNs + rig_.frameTimeNs(k); }
	// Processes every slot whose time is <= now.
	void pump();
	uint64_t nextSlot() const { return nextSlot_; }
	// The last scene handed to the renderer (its slot: lastSceneSlot()).
	const Scene &lastScene() const { return scene_; }
	uint64_t lastSceneSlot() const { return lastSceneSlot_; }
	// Whether slot k's pulse is missed (deterministic per seed).
	bool pulseMissed(uint64_t k) const;

private:
	friend class SimCamera;
	friend class SimTrigger;
	void timeMoved() override { pump(); }
	void processSlot(uint64_t k);

	common::Rig rig_;
	SimConfig config_;
	SceneSource *source_ = nullptr;
	SimClock clock_;
	SimTrigger trigger_;
	std::vector<std::unique_ptr<SimCamera>> cameras_;
	Scene scene_;
	ShadowMap shadow_; // of scene_, shared by all cameras
	bool shadows_ = true;
	uint64_t lastSceneSlot_ = 0;
	uint64_t nextSlot_ = 0;
	bool renderMasks_ = false;
	bool pumping_ = false;
};

} // namespace pirouette::sim
