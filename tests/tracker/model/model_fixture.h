// SPDX-License-Identifier: Apache-2.0
#pragma once

// A small but complete model (q = 2, M = 4, K = 2, Q = 3, 3 blobs) with
// distinct, exactly representable numbers, for round-trip and corruption tests.

#include "pirouette/model/model.h"

namespace pirouette::model::fixture {

inline ModelData smallModel(int M = 4) { return exampleModel(M); }

inline WriteOptions fixedOptions()
{
	WriteOptions o;
	o.producerVersion = 0x000100;
	o.createdUnixSeconds = 1'800'000'000;
	for (int i = 0; i < 32; ++i)
		o.sourceHash[size_t(i)] = uint8_t(i * 7);
	return o;
}

} // namespace pirouette::model::fixture
