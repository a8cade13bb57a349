// SPDX-License-Identifier: Apache-2.0
#include <unistd.h>

#include <cstdio>

#include <gtest/gtest.h>

#include "pirouette/image/image.h"
#include "pirouette/model/schema.h"

#include "model_fixture.h"

using namespace pirouette;
using namespace pirouette::model;

namespace {

image::ImageBuffer encode(const ModelData &m, const WriteOptions &o = fixture::fixedOptions())
{
	image::ImageBuffer img;
	image::Diagnostic why;
	EXPECT_TRUE(encodeModelImage(m, o, img, &why)) << why.message();
	return img;
}

template<typename A, typename B>
void expectSame(const A &a, const B &b, const char *what)
{
	ASSERT_EQ(a.rows(), b.rows()) << what;
	ASSERT_EQ(a.cols(), b.cols()) << what;
	for (Eigen::Index i = 0; i < a.rows(); ++i)
		for (Eigen::Index j = 0; j < a.cols(); ++j)
			ASSERT_EQ(a(i, j), b(i, j)) << what << " (" << i << "," << j << ")";
}

} // namespace

TEST(ModelRoundTrip, EveryNumberSurvives)
{
	const ModelData m = fixture::smallModel();
	const image::ImageBuffer img = encode(m);
	ModelView v;
	image::Diagnostic why;
	ASSERT_TRUE(parseModel(img, {}, v, &why)) << why.message();

	EXPECT_EQ(v.dims().latentDim, 2u);
	EXPECT_EQ(v.dims().pseudoPoints, 4u);
	EXPECT_EQ(v.dims().featureDim, uint32_t(body::kNumFeatures));
	EXPECT_EQ(v.dims().prototypes, 2u);
	EXPECT_EQ(v.dims().vlmmStates, 3u);
	EXPECT_EQ(v.dims().dofs, uint32_t(body::kNumDof));
	EXPECT_EQ(v.dims().segments, uint32_t(body::kNumSegments));
	EXPECT_EQ(v.dims().blobs, 3u);
	EXPECT_EQ(v.dims().particles, 200u);
	EXPECT_EQ(v.dims().vlmmMaxMemory, 3u);
	EXPECT_EQ(v.kernel().alphaRbf, m.kernel.alphaRbf);
	EXPECT_EQ(v.kernel().gamma, m.kernel.gamma);
	EXPECT_EQ(v.kernel().alphaBias, m.kernel.alphaBias);
	EXPECT_EQ(v.kernel().beta, m.kernel.beta);
	expectSame(v.pseudoInputs(), m.pseudoInputs, "pseudoInputs");
	expectSame(v.meanWeights(), m.meanWeights, "meanWeights");
	expectSame(v.varianceMatrix(), m.varianceMatrix, "varianceMatrix");
	expectSame(v.outputMean(), m.outputMean, "outputMean");
	expectSame(v.outputScale(), m.outputScale, "outputScale");
	expectSame(v.protoWeights(), m.protoWeights, "protoWeights");
	expectSame(v.protoMeans(), m.protoMeans, "protoMeans");
	for (uint32_t k = 0; k < 2; ++k) {
		expectSame(v.protoCov(k), m.protoCovs[k], "protoCov");
		const Eigen::MatrixXf L = v.protoChol(k);
		EXPECT_TRUE((L * L.transpose()).isApprox(m.protoCovs[k], 1e-6f));
		EXPECT_TRUE(L.isLowerTriangular());
	}
	expectSame(v.tau(), m.tau, "tau");
	expectSame(v.gamma(), m.gamma, "gamma");
	expectSame(v.initial(), m.initial, "initial");
	ASSERT_EQ(v.blobs().size(), m.blobs.size());
	for (size_t b = 0; b < m.blobs.size(); ++b)
		EXPECT_EQ(memcmp(&v.blobs()[b], &m.blobs[b], sizeof(BlobRecord)), 0) << "blob " << b;
	const body::BodyModelF geo = v.body();
	const body::BodyModelF want = m.body.cast<float>();
	for (int i = 0; i < body::kNumSegments; ++i) {
		EXPECT_EQ(geo.offset[i], want.offset[i]);
		EXPECT_EQ(geo.tip[i], want.tip[i]);
		EXPECT_EQ(geo.radius[i], want.radius[i]);
	}
	for (int i = 0; i < body::kNumDof; ++i)
		EXPECT_STREQ(v.dofs()[i].name, body::kDofs[i].name);
	EXPECT_EQ(v.param("lambda", -1), 0.5f);
	EXPECT_EQ(v.param("root_pos_noise_mm", -1), 20.0f);
	EXPECT_EQ(v.param("absent", -1), -1.0f);
	EXPECT_TRUE(v.hasParam("particles"));

	const ImageInfo &info = v.info();
	EXPECT_EQ(info.createdUnixSeconds, 1'800'000'000u);
	EXPECT_EQ(info.producerVersion, 0x000100u);
	EXPECT_EQ(info.sourceHash, fixture::fixedOptions().sourceHash);
	EXPECT_EQ(info.imageSha256, image::sha256(img.data(), img.size() - 32));
	EXPECT_FALSE(info.isSigned);
	EXPECT_EQ(info.sizeBytes, img.size());
}

TEST(ModelRoundTrip, ViewsPointIntoTheBuffer)
{
	const image::ImageBuffer img = encode(fixture::smallModel());
	ModelView v;
	ASSERT_TRUE(parseModel(img, {}, v));
	const auto *lo = img.data(), *hi = img.data() + img.size();
	const auto *p = reinterpret_cast<const uint8_t *>(v.meanWeights().data());
	EXPECT_TRUE(p >= lo && p < hi);
	EXPECT_EQ(reinterpret_cast<uintptr_t>(p) % 16, 0u);
}

TEST(ModelRoundTrip, EncodingIsDeterministic)
{
	EXPECT_EQ(encode(fixture::smallModel()), encode(fixture::smallModel()));
}

TEST(ModelRoundTrip, FileWriteAndMmapLoad)
{
	char dir[] = "/tmp/pirouette_model_XXXXXX";
	ASSERT_TRUE(mkdtemp(dir));
	const std::string path = std::string(dir) + "/model.pimg";
	image::Diagnostic why;
	ASSERT_TRUE(writeModelImage(fixture::smallModel(), path, fixture::fixedOptions(), &why)) << why.message();
	EXPECT_NE(access((path + ".tmp").c_str(), F_OK), 0) << "temp file left behind";
	LoadedModel lm;
	ASSERT_TRUE(loadModel(path.c_str(), {}, lm, &why)) << why.message();
	EXPECT_TRUE(lm.isLoaded());
	EXPECT_EQ(lm.view().meanWeights()(3, 40), fixture::smallModel().meanWeights(3, 40));
	LoadedModel moved = std::move(lm);
	EXPECT_EQ(moved.view().dims().pseudoPoints, 4u);
	unlink(path.c_str());
	rmdir(dir);
}

TEST(ModelWriter, RefusesBadData)
{
	struct Case {
		const char *name;
		void (*edit)(ModelData &);
		const char *expect;
	} cases[] = {
		{ "shape", [](ModelData &m) { m.meanWeights.resize(3, 41); }, "meanWeights" },
		{ "feature dim",
		  [](ModelData &m) {
			  m.meanWeights.conservativeResize(Eigen::NoChange, 40);
			  m.outputMean.conservativeResize(40);
			  m.outputScale.conservativeResize(40);
		  },
		  "feature dim D = 40" },
		{ "not PD", [](ModelData &m) { m.protoCovs[1](0, 0) = -1; }, "protoCovs[1]" },
		{ "nan", [](ModelData &m) { m.meanWeights(0, 0) = NAN; }, "not finite" },
		{ "gamma", [](ModelData &m) { m.gamma(0, 0) = 0.75f; }, "sums to" },
		{ "tau", [](ModelData &m) { m.tau(2, 1) = 3; }, "tau(2,1)" },
		{ "gamma without tau", [](ModelData &m) { m.tau(0, 0) = -1; }, "no next state" },
		{ "blob bone", [](ModelData &m) { m.blobs[0].bone = 15; }, "bone 15" },
		{ "kernel", [](ModelData &m) { m.kernel.beta = 0; }, "kernel" },
		{ "scale", [](ModelData &m) { m.outputScale(3) = 0; }, "output scale 3" },
		{ "key", [](ModelData &m) { m.setDefault("Bad Key", 1); }, "not in [a-z0-9_.]" },
		{ "particles", [](ModelData &m) { m.setDefault("particles", 1.5f); }, "particles" },
	};
	for (const Case &c : cases) {
		ModelData m = fixture::smallModel();
		c.edit(m);
		image::ImageBuffer img;
		image::Diagnostic why;
		EXPECT_FALSE(encodeModelImage(m, fixture::fixedOptions(), img, &why)) << c.name;
		EXPECT_NE(std::string(why.message()).find(c.expect), std::string::npos)
			<< c.name << ": " << why.message();
		EXPECT_TRUE(img.empty());
	}
}

TEST(ModelWriter, FailedWriteLeavesNoFile)
{
	ModelData m = fixture::smallModel();
	m.kernel.gamma = -1;
	char dir[] = "/tmp/pirouette_model_XXXXXX";
	ASSERT_TRUE(mkdtemp(dir));
	const std::string path = std::string(dir) + "/model.pimg";
	EXPECT_FALSE(writeModelImage(m, path, fixture::fixedOptions()));
	EXPECT_NE(access(path.c_str(), F_OK), 0);
	EXPECT_NE(access((path + ".tmp").c_str(), F_OK), 0);
	rmdir(dir);
}

TEST(ModelRoundTrip, NoBlobsNoDefaults)
{
	ModelData m = fixture::smallModel();
	m.blobs.clear();
	m.defaults.clear();
	const image::ImageBuffer img = encode(m);
	ModelView v;
	image::Diagnostic why;
	ASSERT_TRUE(parseModel(img, {}, v, &why)) << why.message();
	EXPECT_EQ(v.blobs().size(), 0u);
	EXPECT_EQ(v.dims().particles, 0u);
	EXPECT_EQ(v.param("lambda", 0.25f), 0.25f);
}

TEST(ModelRoundTrip, SourceHasherIsSha256)
{
	SourceHasher h;
	h.update("ab", 2);
	h.update("c", 1);
	EXPECT_EQ(h.finish(), image::sha256("abc", 3));
	SourceHasher f;
	EXPECT_FALSE(f.updateFile("/nonexistent/clip.bvh"));
}
