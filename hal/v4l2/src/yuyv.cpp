// SPDX-License-Identifier: Apache-2.0
#include "pirouette/v4l2/camera.h"

namespace pirouette::v4l2 {

namespace {

inline uint8_t clamp8(int v) { return static_cast<uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v)); }

} // namespace

void yuyvToRgb(const uint8_t *yuyv, uint32_t width, uint32_t height, uint32_t stride, uint8_t *rgb)
{
	// BT.601 limited range, 8.8 fixed point (the usual integer form).
	for (uint32_t y = 0; y < height; ++y) {
		const uint8_t *src = yuyv + static_cast<size_t>(y) * stride;
		uint8_t *dst = rgb + static_cast<size_t>(y) * width * 3;
		for (uint32_t x = 0; x < width; x += 2) {
			int u = src[1] - 128;
			int v = src[3] - 128;
			int rv = 409 * v;
			int guv = -100 * u - 208 * v;
			int bu = 516 * u;
			for (int k = 0; k < 2 && x + static_cast<uint32_t>(k) < width; ++k) {
				int c = 298 * (src[k * 2] - 16) + 128;
				dst[0] = clamp8((c + rv) >> 8);
				dst[1] = clamp8((c + guv) >> 8);
				dst[2] = clamp8((c + bu) >> 8);
				dst += 3;
			}
			src += 4;
		}
	}
}

} // namespace pirouette::v4l2
