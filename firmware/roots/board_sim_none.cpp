// SPDX-License-Identifier: Apache-2.0
// Builds without hal_replay and the mocap readers (cross builds: no
// imgcodecs for PNG recordings, no mocap) have no sim board; `pirouette
// firmware` then says so.
#include "roots/board.h"

namespace pirouette::firmware {

std::unique_ptr<BoardRoot> makeSimBoard() { return nullptr; }

} // namespace pirouette::firmware
