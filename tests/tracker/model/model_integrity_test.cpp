// SPDX-License-Identifier: Apache-2.0
#include <algorithm>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "pirouette/image/image.h"
#include "pirouette/model/schema.h"

#include "../../image/reseal.h"
#include "model_fixture.h"

using namespace pirouette;
using namespace pirouette::model;
using image::ImageHeader;

namespace {

image::ImageBuffer smallImage(const uint8_t *secretKey = nullptr)
{
	WriteOptions o = fixture::fixedOptions();
	o.secretKey = secretKey;
	image::ImageBuffer img;
	image::Diagnostic why;
	EXPECT_TRUE(encodeModelImage(fixture::smallModel(), o, img, &why)) << why.message();
	return img;
}

std::string refusal(std::span<const uint8_t> img, const LoadOptions &opts = {})
{
	ModelView v;
	image::Diagnostic why;
	Status s = parseModel(img, opts, v, &why);
	return s ? std::string() : std::string(why.message());
}

// A zero header (and a test failure) when the image is too short to hold one,
// e.g. when smallImage() failed: the tests below then fail, not crash.
ImageHeader header(const image::ImageBuffer &img)
{
	ImageHeader h{};
	if (img.size() < sizeof(h)) {
		ADD_FAILURE() << "image of " << img.size() << " bytes has no header";
		return h;
	}
	memcpy(&h, img.data(), sizeof(h));
	return h;
}

size_t sectionOffset(const image::ImageBuffer &img, uint32_t id)
{
	for (uint32_t i = 0; i < header(img).sectionCount; ++i) {
		image::SectionEntry e;
		memcpy(&e, img.data() + 256 + i * 48, sizeof(e));
		if (e.id == id)
			return size_t(e.offset);
	}
	return 0;
}

void setHeader(image::ImageBuffer &img, const ImageHeader &h) { memcpy(img.data(), &h, sizeof(h)); }

struct Keys {
	uint8_t pk[image::kPublicKeySize], sk[image::kSecretKeySize];
	Keys() { image::generateKeyPair(pk, sk); }
};

} // namespace

TEST(ModelIntegrity, SmallImageIsSmall)
{
	const auto img = smallImage();
	printf("small image: %zu bytes\n", img.size());
	EXPECT_LT(img.size(), 16384u);
	EXPECT_EQ(refusal(img), "");
}

// 8: where std::vector<uint8_t> storage starts on 32-bit ARM glibc.
TEST(ModelIntegrity, MisalignedBufferIsRefused)
{
	const auto good = smallImage();
	image::ImageBuffer shifted(good.size() + 8);
	std::copy(good.begin(), good.end(), shifted.begin() + 8);
	EXPECT_NE(refusal({ shifted.data() + 8, good.size() }).find("not 16-byte aligned"), std::string::npos);
}

TEST(ModelIntegrity, EverySingleBitFlipIsRejected)
{
	const auto good = smallImage();
	image::ImageBuffer img = good;
	uint8_t *p = img.data();
	size_t accepted = 0;
	for (size_t bit = 0; bit < good.size() * 8; ++bit) {
		p[bit / 8] ^= uint8_t(1u << (bit % 8));
		ModelView v;
		if (parseModel({ p, good.size() }, {}, v))
			++accepted;
		p[bit / 8] ^= uint8_t(1u << (bit % 8));
	}
	EXPECT_EQ(accepted, 0u) << "of " << good.size() * 8 << " flips";
	printf("single-bit flips refused: %zu of %zu\n", good.size() * 8 - accepted, good.size() * 8);
}

TEST(ModelIntegrity, EverySingleBitFlipOfASignedImageIsRejectedWithTheKey)
{
	Keys k;
	const auto good = smallImage(k.sk);
	LoadOptions o;
	o.publicKey = k.pk;
	image::ImageBuffer img = good;
	uint8_t *p = img.data();
	size_t accepted = 0;
	// Bits of the trailer (digest + signature) and the header, which hold what
	// the signature protects most directly; the payload is covered above.
	const size_t payload = header(good).payloadSize;
	for (size_t bit = 0; bit < good.size() * 8; ++bit) {
		if (bit / 8 >= 256 && bit / 8 < payload && bit % 5)
			continue; // sample the body: every fifth bit
		p[bit / 8] ^= uint8_t(1u << (bit % 8));
		ModelView v;
		if (parseModel({ p, good.size() }, o, v))
			++accepted;
		p[bit / 8] ^= uint8_t(1u << (bit % 8));
	}
	EXPECT_EQ(accepted, 0u);
}

TEST(ModelIntegrity, TruncationAtEveryLengthIsRejected)
{
	const auto good = smallImage();
	for (size_t n = 0; n < good.size(); ++n) {
		image::ImageBuffer cut(good.begin(), good.begin() + n);
		EXPECT_NE(refusal(cut), "") << "length " << n;
	}
	auto longer = good;
	longer.push_back(0);
	EXPECT_NE(refusal(longer).find("trailing"), std::string::npos);
	LoadOptions o;
	o.allowTrailingBytes = true; // a flash partition
	EXPECT_EQ(refusal(longer, o), "");
}

TEST(ModelIntegrity, EachFieldHasItsOwnMessage)
{
	const auto good = smallImage();
	auto edit = [&](auto fn, bool doReseal = true) {
		auto img = good;
		ImageHeader h = header(img);
		fn(h, img);
		setHeader(img, h);
		if (doReseal)
			image::testutil::reseal(img);
		return refusal(img);
	};
	EXPECT_NE(edit([](ImageHeader &h, auto &) { h.magic[0] = 'X'; }).find("bad magic"), std::string::npos);
	EXPECT_NE(edit([](ImageHeader &h, auto &) { memset(&h, 0, sizeof(h)); }, false).find("erased"),
		  std::string::npos);
	EXPECT_NE(edit([](ImageHeader &h, auto &) {
			  h.endianTag = __builtin_bswap32(h.endianTag);
		  }).find("wrong endianness"),
		  std::string::npos);
	EXPECT_NE(edit([](ImageHeader &h, auto &) { h.formatVersion = 2; }).find("unsupported format version 2"),
		  std::string::npos);
	EXPECT_NE(edit([](ImageHeader &h, auto &) { h.headerCrc32c ^= 1; }, false).find("header CRC32C"),
		  std::string::npos);
	EXPECT_NE(edit([](ImageHeader &h, auto &) { h.schemaVersion = 9; }).find("schema version 9"),
		  std::string::npos);
	EXPECT_NE(edit([](ImageHeader &h, auto &) { h.schemaId = image::fourcc("XXXX"); }).find("wrong schema"),
		  std::string::npos);
	EXPECT_NE(edit([](ImageHeader &h, auto &) { h.dims[kDimLatent] = 3; }).find("section 'GPXU': shape 4 x 2"),
		  std::string::npos);
	EXPECT_NE(edit([](ImageHeader &h, auto &) { h.dims[kDimLatent] = 0; }).find("latent dim q = 0"),
		  std::string::npos);
	EXPECT_NE(edit([](ImageHeader &h, auto &) { h.dims[kDimPseudo] = 5000; }).find("exceeds the capacity"),
		  std::string::npos);
	EXPECT_NE(edit([](ImageHeader &h, auto &) { h.dims[kDimFeature] = 40; }).find("feature dim D = 40"),
		  std::string::npos);
	EXPECT_NE(edit([](ImageHeader &h, auto &) { h.dims[20] = 1; }).find("dims[20]"), std::string::npos);
	EXPECT_NE(edit([](ImageHeader &h, auto &) { h.imageSize += 64; }).find("image size"), std::string::npos);
	EXPECT_NE(edit([](ImageHeader &h, auto &) { h.sectionCount = 200; }).find("section count"), std::string::npos);
	EXPECT_NE(edit([](ImageHeader &, auto &img) { img[img.size() - 1] ^= 1; }, false).find("SHA-256"),
		  std::string::npos);
	EXPECT_NE(edit([](ImageHeader &, auto &img) { img[sectionOffset(img, kSecMeanWeights) + 8] ^= 1; }, false)
			  .find("section 2 'GPMW': CRC32C mismatch"),
		  std::string::npos);
	EXPECT_NE(edit([](ImageHeader &, auto &img) { img[300] ^= 1; }, false).find("section table CRC32C"),
		  std::string::npos);
}

TEST(ModelIntegrity, SectionTableLiesAreCaught)
{
	const auto good = smallImage();
	auto editEntry = [&](uint32_t index, auto fn) {
		auto img = good;
		image::SectionEntry e;
		memcpy(&e, img.data() + 256 + index * 48, sizeof(e));
		fn(e);
		memcpy(img.data() + 256 + index * 48, &e, sizeof(e));
		image::testutil::reseal(img);
		return refusal(img);
	};
	EXPECT_NE(editEntry(1, [](auto &e) { e.offset += 4; }).find("aligned"), std::string::npos);
	EXPECT_NE(editEntry(1, [](auto &e) { e.offset = 64; }).find("overlaps"), std::string::npos);
	EXPECT_NE(editEntry(1, [](auto &e) { e.size += 4; }).find("size"), std::string::npos);
	EXPECT_NE(editEntry(1,
			    [](auto &e) {
				    e.rows = 0xffffffffu;
				    e.cols = 0xffffffffu;
			    })
			  .find("size"),
		  std::string::npos);
	EXPECT_NE(editEntry(2, [](auto &e) { e.elemType = 7; }).find("unknown element type"), std::string::npos);
	EXPECT_NE(editEntry(2, [](auto &e) { e.id = image::fourcc("GPXU"); }).find("duplicate"), std::string::npos);
	EXPECT_NE(editEntry(2, [](auto &e) { e.id = image::fourcc("ZZZZ"); }).find("missing section 'GPMW'"),
		  std::string::npos);
	EXPECT_NE(editEntry(15, [](auto &e) { e.offset = uint64_t(1) << 40; }).find("past the payload"),
		  std::string::npos);
}

TEST(ModelIntegrity, CapacitiesFromTheRigConfig)
{
	const auto img = smallImage();
	LoadOptions o;
	o.limits.maxParticles = 100; // the fixture asks for 200
	EXPECT_NE(refusal(img, o).find("particles = 200 exceeds the capacity 100"), std::string::npos);
	o = {};
	o.limits.maxPseudoPoints = 3;
	EXPECT_NE(refusal(img, o).find("pseudo-points M = 4 exceeds the capacity 3"), std::string::npos);
}

TEST(ModelIntegrity, Signatures)
{
	Keys k, other;
	const auto signedImg = smallImage(k.sk);
	const auto unsignedImg = smallImage();
	LoadOptions o;
	o.publicKey = k.pk;
	EXPECT_EQ(refusal(signedImg, o), "");
	EXPECT_EQ(refusal(signedImg), ""); // no key configured: integrity only
	EXPECT_NE(refusal(unsignedImg, o).find("unsigned image refused"), std::string::npos);
	LoadOptions wrong;
	wrong.publicKey = other.pk;
	EXPECT_NE(refusal(signedImg, wrong).find("signature does not verify"), std::string::npos);

	// Tampered and re-checksummed by someone without the key.
	auto tampered = signedImg;
	tampered[sectionOffset(tampered, kSecMeanWeights) + 8] ^= 0x10;
	image::testutil::reseal(tampered);
	EXPECT_NE(refusal(tampered, o).find("signature does not verify"), std::string::npos) << refusal(tampered, o);

	// Signature stripped (flag cleared, sizes and checksums fixed up).
	image::ImageBuffer stripped;
	ASSERT_TRUE(image::resignImage(signedImg, nullptr, stripped));
	EXPECT_NE(refusal(stripped, o).find("unsigned"), std::string::npos);
	// Re-signed by the right key: accepted; signature marked as checked.
	image::ImageBuffer resigned;
	ASSERT_TRUE(image::resignImage(unsignedImg, k.sk, resigned));
	ModelView v;
	ASSERT_TRUE(parseModel(resigned, o, v));
	EXPECT_TRUE(v.info().isSigned);
	EXPECT_TRUE(v.info().signatureChecked);
}
