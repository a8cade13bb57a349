// SPDX-License-Identifier: Apache-2.0
#pragma once

// Umbrella header of the body model (tracker_body).
#include "pirouette/body/body_model.h"
#include "pirouette/body/features.h"
#include "pirouette/body/rotation.h"
