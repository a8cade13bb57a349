// SPDX-License-Identifier: Apache-2.0
#include <array>

#include "pirouette/image/image.h"

namespace pirouette::image {
namespace {

// Slicing-by-8 tables for the reflected Castagnoli polynomial, built at
// compile time: fast enough to check a few MB at boot without hardware CRC.
constexpr uint32_t kPoly = 0x82f63b78u;

constexpr std::array<std::array<uint32_t, 256>, 8> makeTables()
{
	std::array<std::array<uint32_t, 256>, 8> t{};
	for (uint32_t i = 0; i < 256; ++i) {
		uint32_t c = i;
		for (int k = 0; k < 8; ++k)
			c = (c & 1) ? (c >> 1) ^ kPoly : c >> 1;
		t[0][i] = c;
	}
	for (uint32_t i = 0; i < 256; ++i)
		for (int s = 1; s < 8; ++s)
			t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xff];
	return t;
}
constexpr auto kTables = makeTables();

} // namespace

uint32_t crc32c(const void *data, size_t size, uint32_t crc)
{
	const uint8_t *p = static_cast<const uint8_t *>(data);
	crc = ~crc;
	while (size >= 8) {
		uint32_t lo =
			crc ^ (uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24);
		uint32_t hi = uint32_t(p[4]) | uint32_t(p[5]) << 8 | uint32_t(p[6]) << 16 | uint32_t(p[7]) << 24;
		crc = kTables[7][lo & 0xff] ^ kTables[6][(lo >> 8) & 0xff] ^ kTables[5][(lo >> 16) & 0xff] ^
		      kTables[4][lo >> 24] ^ kTables[3][hi & 0xff] ^ kTables[2][(hi >> 8) & 0xff] ^
		      kTables[1][(hi >> 16) & 0xff] ^ kTables[0][hi >> 24];
		p += 8;
		size -= 8;
	}
	while (size--)
		crc = (crc >> 8) ^ kTables[0][(crc ^ *p++) & 0xff];
	return ~crc;
}

} // namespace pirouette::image
