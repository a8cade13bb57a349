// SPDX-License-Identifier: Apache-2.0
// Builds without the simulator's mocap readers (cross builds) have no sim
// board; `pirouette firmware` then says so (recordings run on the replay
// board there: --board replay).
#include "roots/board.h"

namespace pirouette::firmware {

std::unique_ptr<BoardRoot> makeSimBoard() { return nullptr; }

} // namespace pirouette::firmware
