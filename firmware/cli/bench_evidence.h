// SPDX-License-Identifier: Apache-2.0
#pragma once

namespace pirouette::cli {

// `pirouette bench evidence`: the blob fit started from the true pose.
int benchEvidence(int argc, char **argv);

} // namespace pirouette::cli
