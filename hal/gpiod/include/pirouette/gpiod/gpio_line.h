// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cstdint>

namespace pirouette::gpiod {

// One GPIO line, the seam between the trigger logic and a libgpiod version
// (gpiod_v1.cpp for libgpiod 1.6; a libgpiod 2.x sibling implements the same).
// Values are logical: 1 = active, with the polarity handled by activeLow at
// request time. Calls return 0 (or a count) on success, a negative errno else.
class GpioLine
{
public:
	struct Edge {
		int64_t timestampNs = 0; // kernel timestamp (CLOCK_MONOTONIC on Linux >= 5.7)
		bool rising = true;      // logical: inactive -> active
	};
	virtual ~GpioLine() = default;
	virtual int requestOutput(const char *chip, unsigned offset, bool activeLow, int initial) = 0;
	// Requests edge events for inactive -> active transitions.
	virtual int requestEdges(const char *chip, unsigned offset, bool activeLow) = 0;
	virtual int setValue(int value) = 0;
	// 1 when an edge is pending, 0 on timeout.
	virtual int waitEdge(int64_t timeoutNs) = 0;
	virtual int readEdge(Edge &out) = 0;
	virtual void release() = 0;
};

// libgpiod 1.6 (Debian 12). Chip by name ("gpiochip0"), path, label or number.
class GpiodV1Line final : public GpioLine
{
public:
	explicit GpiodV1Line(const char *consumer = "pirouette");
	~GpiodV1Line() override;
	GpiodV1Line(const GpiodV1Line &) = delete;
	GpiodV1Line &operator=(const GpiodV1Line &) = delete;
	int requestOutput(const char *chip, unsigned offset, bool activeLow, int initial) override;
	int requestEdges(const char *chip, unsigned offset, bool activeLow) override;
	int setValue(int value) override;
	int waitEdge(int64_t timeoutNs) override;
	int readEdge(Edge &out) override;
	void release() override;

private:
	int open(const char *chip, unsigned offset);
	const char *consumer_;
	void *chip_ = nullptr; // struct gpiod_chip *, opaque so gpiod.h stays in the .cpp
	void *line_ = nullptr; // struct gpiod_line *
};

} // namespace pirouette::gpiod
