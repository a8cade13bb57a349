// SPDX-License-Identifier: Apache-2.0
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "pirouette/image/image.h"
#include "pirouette/image/mapping.h"

#include "reseal.h"

using namespace pirouette;
using namespace pirouette::image;

namespace {

constexpr uint32_t kTestSchema = fourcc("TEST");

// A tiny image: two sections, one of them empty.
ImageBuffer tinyImage(const uint8_t *sk = nullptr)
{
	ImageBuilder b(kTestSchema, 3);
	b.setDim(0, 7);
	b.setCreated(1234);
	b.setProducerVersion(0x010203);
	const float f[6] = { 1, 2, 3, 4, 5, 6 };
	EXPECT_TRUE(b.addSection(fourcc("FLTS"), ElemType::F32, 2, 3, f, sizeof(f)));
	EXPECT_TRUE(b.addSection(fourcc("NONE"), ElemType::U8, 0, 16, nullptr, 0));
	const int32_t i[2] = { -1, 5 };
	EXPECT_TRUE(b.addSection(fourcc("INTS"), ElemType::I32, 1, 2, i, sizeof(i)));
	return b.finish(sk);
}

std::string check(std::span<const uint8_t> img, const VerifyOptions &o = {})
{
	ImageView v;
	Diagnostic why;
	return verifyImage(img, o, v, &why) ? std::string() : std::string(why.message());
}

} // namespace

TEST(Crc32c, KnownVectors)
{
	EXPECT_EQ(crc32c("123456789", 9), 0xe3069283u); // the CRC-32C check value
	EXPECT_EQ(crc32c("", 0), 0u);
	std::vector<uint8_t> zeros(32, 0);
	EXPECT_EQ(crc32c(zeros.data(), zeros.size()), 0x8a9136aau); // RFC 3720 B.4
	// Incremental == one shot, at every split (exercises the 8-byte loop and the tail).
	const char *s = "The quick brown fox jumps over the lazy dog";
	const size_t n = strlen(s);
	for (size_t k = 0; k <= n; ++k)
		EXPECT_EQ(crc32c(s + k, n - k, crc32c(s, k)), crc32c(s, n));
}

TEST(Container, LayoutAndViews)
{
	const auto img = tinyImage();
	ImageView v;
	ASSERT_TRUE(verifyImage(img, {}, v));
	EXPECT_EQ(v.header().sectionCount, 3u);
	EXPECT_EQ(v.header().dims[0], 7u);
	EXPECT_EQ(v.header().createdUnixSeconds, 1234u);
	const SectionEntry *e = v.find(fourcc("FLTS"));
	ASSERT_NE(e, nullptr);
	EXPECT_EQ(e->offset % kSectionAlign, 0u);
	EXPECT_EQ(e->rows, 2u);
	float f[6];
	memcpy(f, v.bytes(*e).data(), sizeof(f));
	EXPECT_EQ(f[5], 6.0f);
	EXPECT_EQ(v.find(fourcc("NONE"))->size, 0u);
	EXPECT_EQ(v.find(fourcc("XXXX")), nullptr);
	EXPECT_EQ(img.size(), v.header().imageSize);
	EXPECT_EQ(v.header().payloadSize + kDigestSize, img.size());
	EXPECT_FALSE(v.isSigned());
}

TEST(Container, EverySingleBitFlipIsRejected)
{
	const auto good = tinyImage();
	auto img = good;
	for (size_t bit = 0; bit < img.size() * 8; ++bit) {
		img[bit / 8] ^= uint8_t(1u << (bit % 8));
		EXPECT_NE(check(img), "") << "bit " << bit;
		img[bit / 8] ^= uint8_t(1u << (bit % 8));
	}
	EXPECT_EQ(img, good);
}

// Every single-bit flip is reported as a corruption of the region it hit,
// by the check that guards that region: the header by its CRC, the section
// table by its CRC, each section's data by that section's CRC (naming the
// section), padding as padding, the digest by the SHA-256. A verifier that
// skipped one of those checks would still refuse the image (the SHA-256
// covers the whole payload) but with the wrong message, and fail here.
TEST(Container, EveryCorruptionNamesItsRegion)
{
	uint8_t pk[kPublicKeySize], sk[kSecretKeySize];
	generateKeyPair(pk, sk);
	const auto good = tinyImage(sk);
	VerifyOptions o;
	o.publicKey = pk;
	ASSERT_EQ(check(good, o), "");
	ImageView v;
	ASSERT_TRUE(verifyImage(good, o, v));
	const ImageHeader &h = v.header();
	auto img = good;
	auto flipAll = [&](size_t from, size_t to, const std::string &expect, const char *region) {
		ASSERT_LT(from, to) << region;
		for (size_t byte = from; byte < to; ++byte)
			for (int bit = 0; bit < 8; ++bit) {
				img[byte] ^= uint8_t(1u << bit);
				EXPECT_NE(check(img, o).find(expect), std::string::npos)
					<< region << ", byte " << byte << " bit " << bit << ": " << check(img, o);
				img[byte] ^= uint8_t(1u << bit);
			}
	};
	// Header fields that only the CRC guards (the creation time, the source
	// hash, the schema's dims), and the CRC itself.
	flipAll(offsetof(ImageHeader, createdUnixSeconds), offsetof(ImageHeader, producerVersion),
		"header CRC32C mismatch", "header: created");
	flipAll(offsetof(ImageHeader, sourceHash), offsetof(ImageHeader, reserved), "header CRC32C mismatch",
		"header: source hash, dims");
	flipAll(offsetof(ImageHeader, headerCrc32c), kHeaderSize, "header CRC32C mismatch", "header: its CRC");
	// Each table entry's data CRC field: only the table's CRC guards it.
	const size_t table = kHeaderSize;
	for (uint32_t i = 0; i < h.sectionCount; ++i) {
		const size_t crcAt = table + i * kSectionEntrySize + offsetof(SectionEntry, crc32c);
		flipAll(crcAt, crcAt + 4, "section table CRC32C mismatch", "table: section crc field");
	}
	// Each section's data, by name.
	int withData = 0;
	for (uint32_t i = 0; i < h.sectionCount; ++i) {
		const SectionEntry &e = v.sections()[i];
		if (!e.size)
			continue;
		withData++;
		char name[5] = {};
		memcpy(name, &e.id, 4);
		const std::string expect = "section " + std::to_string(i) + " '" + name + "': CRC32C mismatch";
		flipAll(e.offset, e.offset + e.size, expect, name);
	}
	EXPECT_EQ(withData, 2);
	// Padding after the first section, the digest, the signature.
	const SectionEntry &first = v.sections()[0];
	flipAll(first.offset + first.size, v.sections()[1].offset, "non-zero padding", "padding");
	flipAll(h.payloadSize, h.payloadSize + kDigestSize, "SHA-256 mismatch", "digest");
	flipAll(h.payloadSize + kDigestSize, h.imageSize, "signature", "signature");
	EXPECT_EQ(img, good);
}

TEST(Container, TruncationAtEveryLength)
{
	const auto good = tinyImage();
	for (size_t n = 0; n < good.size(); ++n)
		EXPECT_NE(check({ good.begin(), good.begin() + long(n) }), "") << n;
}

// The header and section table are read in place: a buffer that does not
// start on kImageAlign is refused before any byte of it is read (on 32-bit
// ARM std::vector<uint8_t> storage is only 8-byte aligned).
TEST(Container, MisalignedBufferIsRefused)
{
	const auto good = tinyImage();
	ImageBuffer shifted(good.size() + kImageAlign);
	for (size_t off = 1; off < kImageAlign; ++off) {
		std::copy(good.begin(), good.end(), shifted.begin() + long(off));
		EXPECT_NE(check({ shifted.data() + off, good.size() }).find("not 16-byte aligned"), std::string::npos)
			<< off;
	}
	EXPECT_EQ(reinterpret_cast<uintptr_t>(good.data()) % kImageAlign, 0u);
	EXPECT_EQ(check(good), "");
}

TEST(Container, SchemaAndDuplicates)
{
	VerifyOptions o;
	o.expectSchemaId = fourcc("PMDL");
	EXPECT_NE(check(tinyImage(), o).find("wrong schema 'TEST'"), std::string::npos);
	ImageBuilder b(kTestSchema, 1);
	const uint8_t x = 1;
	EXPECT_TRUE(b.addSection(fourcc("AAAA"), ElemType::U8, 1, 1, &x, 1));
	EXPECT_FALSE(b.addSection(fourcc("AAAA"), ElemType::U8, 1, 1, &x, 1));
	EXPECT_FALSE(b.addSection(fourcc("BBBB"), ElemType::F32, 1, 1, &x, 1)); // size != shape
}

TEST(Container, PaddingMustBeZero)
{
	auto img = tinyImage();
	ImageView v;
	ASSERT_TRUE(verifyImage(img, {}, v));
	const SectionEntry *e = v.find(fourcc("FLTS"));
	img[e->offset + e->size + 1] = 0xaa; // padding after FLTS
	testutil::reseal(img);
	EXPECT_NE(check(img).find("non-zero padding"), std::string::npos);
}

TEST(Container, ReservedAndFlags)
{
	auto edit = [](auto fn) {
		auto img = tinyImage();
		ImageHeader h;
		memcpy(&h, img.data(), sizeof(h));
		fn(h);
		memcpy(img.data(), &h, sizeof(h));
		testutil::reseal(img);
		return check(img);
	};
	EXPECT_NE(edit([](ImageHeader &h) { h.flags |= 0x80; }).find("unknown header flags"), std::string::npos);
	EXPECT_NE(edit([](ImageHeader &h) { h.reserved[3] = 1; }).find("reserved"), std::string::npos);
	EXPECT_NE(edit([](ImageHeader &h) { h.headerSize = 128; }).find("header size"), std::string::npos);
	EXPECT_NE(edit([](ImageHeader &h) { h.imageSize = uint64_t(1) << 40; }).find("limit"), std::string::npos);
	EXPECT_NE(edit([](ImageHeader &h) { h.payloadSize -= 64; }).find("size"), std::string::npos);
}

TEST(Container, SignAndResign)
{
	uint8_t pk[kPublicKeySize], sk[kSecretKeySize], pk2[kPublicKeySize], sk2[kSecretKeySize];
	generateKeyPair(pk, sk);
	generateKeyPair(pk2, sk2);
	const auto s = tinyImage(sk);
	VerifyOptions o;
	o.publicKey = pk;
	EXPECT_EQ(check(s, o), "");
	ImageView v;
	ASSERT_TRUE(verifyImage(s, o, v));
	EXPECT_TRUE(v.isSigned());
	EXPECT_TRUE(v.signatureChecked());
	EXPECT_EQ(s.size(), tinyImage().size() + kSignatureSize);
	o.publicKey = pk2;
	EXPECT_NE(check(s, o).find("signature"), std::string::npos);
	ImageBuffer r;
	ASSERT_TRUE(resignImage(s, sk2, r));
	EXPECT_EQ(check(r, o), "");
	ASSERT_TRUE(resignImage(s, nullptr, r));
	EXPECT_EQ(r, tinyImage()); // stripping gives back the unsigned image, byte for byte
	EXPECT_NE(check(r, o).find("unsigned image refused"), std::string::npos);
}

TEST(Keys, HexParsing)
{
	uint8_t k[4];
	EXPECT_TRUE(parseHexKey("  0a1B2c3d\n", k, 4));
	EXPECT_EQ(k[1], 0x1b);
	EXPECT_FALSE(parseHexKey("0a1b2c", k, 4));
	EXPECT_FALSE(parseHexKey("0a1b2c3d4e", k, 4));
	EXPECT_FALSE(parseHexKey("0a1b2c3g", k, 4));
	EXPECT_FALSE(parseHexKey("0a1b2c3d x", k, 4));
}

TEST(Mapping, MapsAFileReadOnly)
{
	char path[] = "/tmp/pirouette_map_XXXXXX";
	int fd = mkstemp(path);
	ASSERT_GE(fd, 0);
	const auto img = tinyImage();
	ASSERT_EQ(write(fd, img.data(), img.size()), ssize_t(img.size()));
	close(fd);
	Mapping m;
	Diagnostic why;
	ASSERT_TRUE(m.open(path, &why)) << why.message();
	EXPECT_FALSE(m.isBlockDevice());
	ASSERT_EQ(m.bytes().size(), img.size());
	EXPECT_EQ(memcmp(m.bytes().data(), img.data(), img.size()), 0);
	EXPECT_EQ(reinterpret_cast<uintptr_t>(m.bytes().data()) % 4096, 0u);
	Mapping moved = std::move(m);
	EXPECT_FALSE(m.isOpen());
	EXPECT_TRUE(moved.isOpen());
	unlink(path);

	Mapping missing;
	why.clear();
	EXPECT_FALSE(missing.open("/nonexistent/slot", &why));
	EXPECT_NE(std::string(why.message()).find("cannot open"), std::string::npos);
	why.clear();
	EXPECT_FALSE(missing.open("/dev/null", &why)); // a character device
	EXPECT_NE(std::string(why.message()).find("neither"), std::string::npos);
}
