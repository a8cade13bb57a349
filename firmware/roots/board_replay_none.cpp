// SPDX-License-Identifier: Apache-2.0
// Builds without hal_replay (no libspng found) have no replay board;
// `pirouette firmware --board replay` then says so.
#include "roots/board.h"

namespace pirouette::firmware {

std::unique_ptr<BoardRoot> makeReplayBoard() { return nullptr; }

} // namespace pirouette::firmware
