// SPDX-License-Identifier: Apache-2.0
// The health record's JSON: valid JSON for every value (no bare nan), names
// escaped, a buffer that is too small refused instead of cut.
#include <cmath>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "pirouette/hal/status.h"

using namespace pirouette::hal;

namespace {

StatusRecord sample()
{
	StatusRecord r;
	r.uptimeS = 3600;
	r.state = BoxState::Tracking;
	r.fps = 29.97f;
	r.frames = 107892;
	r.deadlineMisses = 3;
	r.stages[2] = { 4.1f, 6.2f };
	r.cameraCount = 2;
	std::strcpy(r.cameras[0].name, "office0");
	r.cameras[0].present = true;
	r.cameras[0].delivered = 107892;
	std::strcpy(r.cameras[1].name, "we\"ird\\");
	r.cameras[1].dropped = 12;
	r.cameras[1].device = DeviceState::Reconnecting;
	r.cameras[1].reconnects = 2;
	r.trigger = DeviceState::Reconnecting;
	r.modelState = 1;
	r.canState = 2;
	r.modelSlot = 'B';
	r.modelVersion = 3;
	std::strcpy(r.modelId, "1e7f7f858a4ca028");
	r.modelCreatedS = 1797922196;
	r.signatureState = 1;
	return r;
}

} // namespace

TEST(StatusJson, Fields)
{
	char buf[2048];
	const int n = formatStatusJson(sample(), "kiosk-07", buf, sizeof(buf));
	ASSERT_GT(n, 0);
	const std::string s(buf, static_cast<size_t>(n));
	EXPECT_EQ(s.front(), '{');
	EXPECT_EQ(s.back(), '}');
	for (const char *want :
	     { "\"box\":\"kiosk-07\"", "\"state\":\"tracking\"", "\"uptime_s\":3600", "\"fps\":29.970",
	       "\"deadline_misses\":3", "\"evidence\":{\"p50\":4.100,\"p99\":6.200}",
	       "\"name\":\"office0\",\"present\":true,\"device\":\"ok\",\"reconnects\":0,\"delivered\":107892",
	       "\"name\":\"we\\\"ird\\\\\",\"present\":false,\"device\":\"reconnecting\",\"reconnects\":2",
	       "\"trigger\":\"reconnecting\"", "\"can\":{\"state\":\"bus_off\"",
	       "\"model\":{\"slot\":\"B\",\"version\":3,\"id\":\"1e7f7f858a4ca028\",\"created\":1797922196,"
	       "\"signature\":\"verified\",\"state\":\"trial\"}" })
		EXPECT_NE(s.find(want), std::string::npos) << want << "\n" << s;
}

TEST(StatusJson, CanInterfaceDownIsNamed)
{
	StatusRecord r = sample();
	r.canState = 4;
	char buf[2048];
	const int n = formatStatusJson(r, "b", buf, sizeof(buf));
	ASSERT_GT(n, 0);
	EXPECT_NE(std::string(buf).find("\"can\":{\"state\":\"down\""), std::string::npos) << buf;
}

TEST(StatusJson, NonFiniteNumbersAreNull)
{
	StatusRecord r = sample();
	r.fps = std::nanf("");
	r.stages[0].p99Ms = INFINITY;
	char buf[2048];
	const int n = formatStatusJson(r, "b", buf, sizeof(buf));
	ASSERT_GT(n, 0);
	const std::string s(buf, static_cast<size_t>(n));
	EXPECT_NE(s.find("\"fps\":null"), std::string::npos) << s;
	EXPECT_NE(s.find("\"p99\":null"), std::string::npos) << s;
	EXPECT_EQ(s.find("nan"), std::string::npos) << s;
	EXPECT_EQ(s.find("inf"), std::string::npos) << s;
}

TEST(StatusJson, TooSmallBufferIsRefused)
{
	char buf[64];
	EXPECT_EQ(formatStatusJson(sample(), "b", buf, sizeof(buf)), -1);
	// The largest record (8 cameras with long names) fits the MQTT sink's buffer.
	StatusRecord r = sample();
	r.cameraCount = StatusRecord::kMaxCameras;
	for (auto &c : r.cameras) {
		std::memset(c.name, 'x', sizeof(c.name) - 1);
		c.delivered = c.dropped = c.late = c.reconnects = UINT64_MAX;
		c.device = DeviceState::Reconnecting;
	}
	r.trigger = DeviceState::Reconnecting;
	r.modelState = 2;
	r.canState = 4;
	r.frames = r.deadlineMisses = r.skippedTriggerSlots = r.droppedSets = r.lostFrames = UINT64_MAX;
	char big[kStatusJsonMax];
	EXPECT_GT(formatStatusJson(r, "0123456789abcdef0123456789abcdef", big, sizeof(big)), 0);
}
