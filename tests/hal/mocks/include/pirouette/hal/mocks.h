// SPDX-License-Identifier: Apache-2.0
#pragma once

// GMock mocks of the HAL interfaces, for unit tests of code that talks to a
// Camera, Trigger, Clock or PoseSink. Link the INTERFACE target `hal_mocks`.
//
//   pirouette::hal::MockCamera cam;
//   EXPECT_CALL(cam, dequeue(testing::_, testing::_)).WillOnce(...);
//
// FakeClock is a hand-written Clock (no expectations needed): virtual time
// that sleepUntilNs() advances.

#include <gmock/gmock.h>

#include "pirouette/hal/camera.h"
#include "pirouette/hal/clock.h"
#include "pirouette/hal/pose_sink.h"
#include "pirouette/hal/trigger.h"

#include "../../../../v4l2/manual_clock.h"

namespace pirouette::hal {

class MockCamera : public Camera
{
public:
	MOCK_METHOD(const char *, name, (), (const, override));
	MOCK_METHOD(CameraState, state, (), (const, override));
	MOCK_METHOD(Status, configure, (const CameraConfig &config), (override));
	MOCK_METHOD(Status, start, (), (override));
	MOCK_METHOD(Status, stop, (), (override));
	MOCK_METHOD(Status, dequeue, (FrameBuffer & out, int64_t timeoutNs), (override));
	MOCK_METHOD(Status, release, (const FrameBuffer &frame), (override));
};

class MockTrigger : public Trigger
{
public:
	MOCK_METHOD(Status, configure, (const TriggerConfig &config), (override));
	MOCK_METHOD(Status, start, (), (override));
	MOCK_METHOD(Status, stop, (), (override));
	MOCK_METHOD(Status, waitEdge, (TriggerEdge & out, int64_t timeoutNs), (override));
};

class MockClock : public Clock
{
public:
	MOCK_METHOD(int64_t, nowNs, (), (const, override));
	MOCK_METHOD(void, sleepUntilNs, (int64_t t), (override));
};

class MockPoseSink : public PoseSink
{
public:
	MOCK_METHOD(const char *, name, (), (const, override));
	MOCK_METHOD(Status, publish, (const PoseMessage &pose), (override));
};

// The tests' one fake clock: time moves only when told or when someone
// sleeps (tests/hal/v4l2/manual_clock.h).
using FakeClock = test::ManualClock;

} // namespace pirouette::hal
