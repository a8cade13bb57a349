// SPDX-License-Identifier: Apache-2.0
#pragma once

#include <cerrno>

#include "pirouette/gpiod/gpio_line.h"

namespace pirouette::gpiod::test {

// A GPIO line that takes every request and never sees an edge: for tests
// that need a trigger built but not its pulses.
class QuietLine : public GpioLine
{
public:
	int requestOutput(const char *, unsigned, bool, int) override { return 0; }
	int requestEdges(const char *, unsigned, bool) override { return 0; }
	int setValue(int) override { return 0; }
	int waitEdge(int64_t) override { return 0; }
	int readEdge(Edge &) override { return -EAGAIN; }
	void release() override {}
};

} // namespace pirouette::gpiod::test
