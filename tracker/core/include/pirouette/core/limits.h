// SPDX-License-Identifier: Apache-2.0
#pragma once

namespace pirouette::core {

// Compile-time maxima of everything the tracker sizes at init(). The model
// image and the rig config choose the actual sizes; init() refuses anything
// larger with a message naming the quantity.
constexpr int kMaxParticles = 4096;
constexpr int kMaxLatentDim = 8;                    // q (paper: 3 for jumping jacks, 5 for ballet)
constexpr int kMaxAugmentedDim = 2 * kMaxLatentDim; // [x, x_dot]
constexpr int kMaxPseudoInputs = 512;               // M (paper: 100 and 200)
constexpr int kMaxFeatureDim = 64;                  // D (19 + 19 + 3 = 41)
constexpr int kMaxPrototypes = 256;                 // K (paper: 15 and 71)
constexpr int kMaxVlmmStates = 8192;                // |Q|
constexpr int kMaxJointAngles = 19;                 // the body model's 1-DOF joints
constexpr int kMaxPredictedPoses = 8;               // initialisations handed to the evidence stage
constexpr int kMaxAnnealingLayers = 10;

} // namespace pirouette::core
