// SPDX-License-Identifier: Apache-2.0
// Builds without hal_replay (cross builds: no imgcodecs for PNG recordings)
// have no sim board; `pirouette run` then says so.
#include "roots/board.h"

namespace pirouette::firmware {

std::unique_ptr<BoardRoot> makeSimBoard()
{
	return nullptr;
}

} // namespace pirouette::firmware
