// SPDX-License-Identifier: Apache-2.0
// Everything that depends on the libgpiod 1.x API lives in this file.
#include <cerrno>
#include <ctime>

#include <gpiod.h>

#include "pirouette/gpiod/gpio_line.h"

namespace pirouette::gpiod {

namespace {
gpiod_chip *chipOf(void *p) { return static_cast<gpiod_chip *>(p); }
gpiod_line *lineOf(void *p) { return static_cast<gpiod_line *>(p); }
} // namespace

GpiodV1Line::GpiodV1Line(const char *consumer) : consumer_(consumer) {}

GpiodV1Line::~GpiodV1Line() { release(); }

int GpiodV1Line::open(const char *chip, unsigned offset)
{
	release();
	gpiod_chip *c = gpiod_chip_open_lookup(chip);
	if (!c)
		return errno ? -errno : -ENODEV;
	gpiod_line *l = gpiod_chip_get_line(c, offset);
	if (!l) {
		int e = errno ? -errno : -EINVAL;
		gpiod_chip_close(c);
		return e;
	}
	chip_ = c;
	line_ = l;
	return 0;
}

int GpiodV1Line::requestOutput(const char *chip, unsigned offset, bool activeLow, int initial)
{
	int r = open(chip, offset);
	if (r < 0)
		return r;
	int flags = activeLow ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
	if (gpiod_line_request_output_flags(lineOf(line_), consumer_, flags, initial) < 0) {
		r = -errno;
		release();
		return r;
	}
	return 0;
}

int GpiodV1Line::requestEdges(const char *chip, unsigned offset, bool activeLow)
{
	int r = open(chip, offset);
	if (r < 0)
		return r;
	// With ACTIVE_LOW the kernel reports a physical falling edge as rising.
	int flags = activeLow ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
	if (gpiod_line_request_rising_edge_events_flags(lineOf(line_), consumer_, flags) < 0) {
		r = -errno;
		release();
		return r;
	}
	return 0;
}

int GpiodV1Line::setValue(int value)
{
	if (!line_)
		return -EBADF;
	return gpiod_line_set_value(lineOf(line_), value) < 0 ? -errno : 0;
}

int GpiodV1Line::waitEdge(int64_t timeoutNs)
{
	if (!line_)
		return -EBADF;
	struct timespec ts = { static_cast<time_t>(timeoutNs / 1000000000), static_cast<long>(timeoutNs % 1000000000) };
	int r = gpiod_line_event_wait(lineOf(line_), &ts);
	if (r < 0)
		return errno == EINTR ? 0 : -errno;
	return r;
}

int GpiodV1Line::readEdge(Edge &out)
{
	if (!line_)
		return -EBADF;
	struct gpiod_line_event ev;
	if (gpiod_line_event_read(lineOf(line_), &ev) < 0)
		return -errno;
	out.timestampNs = static_cast<int64_t>(ev.ts.tv_sec) * 1000000000 + ev.ts.tv_nsec;
	out.rising = ev.event_type == GPIOD_LINE_EVENT_RISING_EDGE;
	return 0;
}

void GpiodV1Line::release()
{
	if (line_)
		gpiod_line_release(lineOf(line_));
	if (chip_)
		gpiod_chip_close(chipOf(chip_));
	line_ = nullptr;
	chip_ = nullptr;
}

} // namespace pirouette::gpiod
