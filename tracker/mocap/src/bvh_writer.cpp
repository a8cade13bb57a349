// SPDX-License-Identifier: Apache-2.0
#include "pirouette/mocap/mocap.h"
namespace pirouette::mocap {
} // namespace pirouette::mocap
