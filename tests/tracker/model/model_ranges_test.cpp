// SPDX-License-Identifier: Apache-2.0
// One validation for verify, install, slot selection and tracker start
// (parseModel): images built by hand past the writer, with values the tracker
// would refuse or misuse (particles above the filter's maximum, degenerate
// body geometry, negative tracker defaults), are refused there, and slot
// selection then falls back to the other slot.
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "pirouette/core/limits.h"
#include "pirouette/image/image.h"
#include "pirouette/image/slots.h"
#include "pirouette/model/schema.h"

#include "../../image/reseal.h"
#include "model_fixture.h"

using namespace pirouette;
using namespace pirouette::model;

namespace {

image::ImageBuffer smallImage(uint64_t created = 1'800'000'000)
{
	WriteOptions o = fixture::fixedOptions();
	o.createdUnixSeconds = created;
	image::ImageBuffer img;
	image::Diagnostic why;
	EXPECT_TRUE(encodeModelImage(fixture::smallModel(), o, img, &why)) << why.message();
	return img;
}

std::string refusal(std::span<const uint8_t> img, const LoadOptions &opts = {})
{
	ModelView v;
	image::Diagnostic why;
	return parseModel(img, opts, v, &why) ? std::string() : std::string(why.message());
}

image::SectionEntry section(const image::ImageBuffer &img, uint32_t id)
{
	image::ImageHeader h;
	memcpy(&h, img.data(), sizeof(h));
	for (uint32_t i = 0; i < h.sectionCount; ++i) {
		image::SectionEntry e;
		memcpy(&e, img.data() + image::kHeaderSize + i * image::kSectionEntrySize, sizeof(e));
		if (e.id == id)
			return e;
	}
	ADD_FAILURE() << "no section " << id;
	return {};
}

// Sets a stored tracker default, past the writer (as a hostile image would).
image::ImageBuffer withDefault(const char *key, float value)
{
	auto img = smallImage();
	const image::SectionEntry e = section(img, kSecDefaults);
	bool found = false;
	for (uint32_t i = 0; i < e.rows; ++i) {
		DefaultRecord r;
		memcpy(&r, img.data() + e.offset + i * sizeof(r), sizeof(r));
		if (!strcmp(r.key, key)) {
			r.value = value;
			memcpy(img.data() + e.offset + i * sizeof(r), &r, sizeof(r));
			found = true;
		}
	}
	EXPECT_TRUE(found) << key;
	image::testutil::reseal(img);
	return img;
}

// Sets one float of the body geometry (BodyModelF flat layout).
image::ImageBuffer withBodyValue(size_t index, float value)
{
	auto img = smallImage();
	const image::SectionEntry e = section(img, kSecBodyGeometry);
	memcpy(img.data() + e.offset + index * sizeof(float), &value, sizeof(float));
	image::testutil::reseal(img);
	return img;
}

constexpr size_t kTip = size_t(body::kNumSegments) * 3, kRadius = size_t(body::kNumSegments) * 6;

} // namespace

TEST(ModelRanges, CompiledLimitsAreTheTrackersOwn)
{
	EXPECT_EQ(kCompiledLimits.maxParticles, uint32_t(core::kMaxParticles));
	EXPECT_LE(kCompiledLimits.maxPseudoPoints, uint32_t(core::kMaxPseudoInputs));
	EXPECT_EQ(refusal(smallImage()), "");
}

TEST(ModelRanges, ParticlesAboveTheFiltersMaximumAreRefusedWhateverTheLimitsSay)
{
	// Header dimension and default together, as a consistent hostile image.
	auto img = withDefault("particles", 8192);
	image::ImageHeader h;
	memcpy(&h, img.data(), sizeof(h));
	h.dims[kDimParticles] = 8192;
	memcpy(img.data(), &h, sizeof(h));
	image::testutil::reseal(img);
	EXPECT_NE(refusal(img).find("particles = 8192 exceeds the capacity 4096"), std::string::npos) << refusal(img);
	// Limits (verify --max-particles, the rig config) can only lower it.
	LoadOptions raised;
	raised.limits.maxParticles = 1u << 20;
	EXPECT_NE(refusal(img, raised).find("exceeds the capacity 4096"), std::string::npos) << refusal(img, raised);
	LoadOptions lowered;
	lowered.limits.maxParticles = 100;
	EXPECT_NE(refusal(smallImage(), lowered).find("exceeds the capacity 100"), std::string::npos);
}

TEST(ModelRanges, TrackerDefaultsAreCheckedAgainstTheParamRanges)
{
	EXPECT_NE(refusal(withDefault("lambda", -1.f)).find("default 'lambda' = -1: expected a number in [0, 1000]"),
		  std::string::npos)
		<< refusal(withDefault("lambda", -1.f));
	EXPECT_NE(refusal(withDefault("lambda", 1e30f)).find("default 'lambda'"), std::string::npos);
	EXPECT_NE(refusal(withDefault("particles", 100.5f)).find("default 'particles'"), std::string::npos);
	for (const ParamRange &r : paramRanges()) {
		EXPECT_LE(r.min, r.max) << r.key;
		EXPECT_EQ(paramRange(r.key), &r);
	}
	EXPECT_EQ(paramRange("no_such_key"), nullptr);
	// The writer refuses what the loader refuses.
	ModelData m = fixture::smallModel();
	m.setDefault("weight_power", -2.f);
	image::ImageBuffer out;
	image::Diagnostic why;
	EXPECT_FALSE(encodeModelImage(m, fixture::fixedOptions(), out, &why));
	EXPECT_NE(std::string(why.message()).find("default 'weight_power'"), std::string::npos) << why.message();
}

TEST(ModelRanges, DegenerateBodyGeometryIsRefused)
{
	// Segment 3's tip at its origin: zero length.
	auto zero = smallImage();
	{
		const image::SectionEntry e = section(zero, kSecBodyGeometry);
		const float z[3] = { 0, 0, 0 };
		memcpy(zero.data() + e.offset + (kTip + 9) * sizeof(float), z, sizeof(z));
		image::testutil::reseal(zero);
	}
	EXPECT_NE(refusal(zero).find("segment 3 ('l_upper_arm'): length 0 mm, expected 1..3000"), std::string::npos)
		<< refusal(zero);
	EXPECT_NE(refusal(withBodyValue(kTip + 1, 1e9f)).find("segment 0 ('pelvis'): length"), std::string::npos)
		<< refusal(withBodyValue(kTip + 1, 1e9f));
	EXPECT_NE(refusal(withBodyValue(kRadius + 2, -1.f)).find("radius"), std::string::npos);
	EXPECT_NE(refusal(withBodyValue(kRadius + 2, 5e3f)).find("radius"), std::string::npos);
	EXPECT_NE(refusal(withBodyValue(0, 1e7f)).find("offset"), std::string::npos);
}

TEST(ModelRanges, SlotSelectionFallsBackToTheOtherSlotWhenTheActiveOneFails)
{
	char tmpl[] = "/tmp/pirouette_ranges_XXXXXX";
	ASSERT_TRUE(mkdtemp(tmpl));
	const std::string a = std::string(tmpl) + "/a", b = std::string(tmpl) + "/b";
	auto write = [](const std::string &p, const image::ImageBuffer &img) {
		std::ofstream(p, std::ios::binary)
			.write(reinterpret_cast<const char *>(img.data()), std::streamsize(img.size()));
	};
	// A: newer, but its stored lambda is negative. B: older and good.
	auto badNewer = withDefault("lambda", -3.f);
	image::ImageHeader h;
	memcpy(&h, badNewer.data(), sizeof(h));
	h.createdUnixSeconds = 1'900'000'000;
	memcpy(badNewer.data(), &h, sizeof(h));
	image::testutil::reseal(badNewer);
	write(a, badNewer);
	write(b, smallImage(1'800'000'000));
	LoadedModel lm;
	image::SlotReport rep;
	ASSERT_TRUE(loadModelFromSlots(a.c_str(), b.c_str(), LoadOptions{}, lm, &rep)) << rep.reason;
	EXPECT_EQ(rep.active, 1);
	EXPECT_NE(std::string(rep.reason).find("default 'lambda'"), std::string::npos) << rep.reason;
	// verify (loadModel) and install (slotValidator) refuse it with the same reason.
	image::Diagnostic why;
	EXPECT_FALSE(loadModel(a.c_str(), LoadOptions{}, lm, &why));
	EXPECT_NE(std::string(why.message()).find("default 'lambda'"), std::string::npos) << why.message();
	LoadOptions lo;
	image::Diagnostic why2;
	EXPECT_FALSE(image::installImage(badNewer, a.c_str(), b.c_str(), slotValidator(lo), nullptr,
					 image::systemFileIo(), &why2));
	EXPECT_NE(std::string(why2.message()).find("default 'lambda'"), std::string::npos) << why2.message();
	unlink(a.c_str());
	unlink(b.c_str());
	rmdir(tmpl);
}
