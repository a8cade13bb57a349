// SPDX-License-Identifier: Apache-2.0
#pragma once

namespace pirouette::cli {

// `pirouette bench suite CONFIG`: the leave-one-take-out accuracy suite.
int benchSuite(int argc, char **argv);

} // namespace pirouette::cli
