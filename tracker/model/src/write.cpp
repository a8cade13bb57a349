// SPDX-License-Identifier: Apache-2.0
#include <cstring>
#include <ctime>
#include <fstream>

#include <Eigen/Cholesky>
#include <sodium.h>

#include "pirouette/image/image.h"
#include "pirouette/model/model.h"
#include "pirouette/model/schema.h"

namespace pirouette::model {
namespace {

using image::Diagnostic;
using image::ElemType;
using image::fail;

Status shape(Diagnostic *why, const char *field, long rows, long cols, long wantRows, long wantCols,
	     const char *wantText)
{
	if (rows == wantRows && cols == wantCols)
		return Status::ok();
	return fail(why, Status::error(-EINVAL, "ModelData shape mismatch"),
		    "ModelData::%s is %ld x %ld, expected %s = %ld x %ld", field, rows, cols, wantText, wantRows,
		    wantCols);
}

// Row-major float copy of an Eigen matrix (the on-disk order).
template<typename Mat>
std::vector<typename Mat::Scalar> rowMajor(const Mat &m)
{
	std::vector<typename Mat::Scalar> v(size_t(m.rows()) * m.cols());
	for (Eigen::Index i = 0; i < m.rows(); ++i)
		for (Eigen::Index j = 0; j < m.cols(); ++j)
			v[size_t(i) * m.cols() + j] = m(i, j);
	return v;
}

uint32_t thisVersion()
{
#ifdef PIROUETTE_VERSION_NUMBER
	return PIROUETTE_VERSION_NUMBER;
#else
	return 0;
#endif
}

} // namespace

void ModelData::setDefault(const char *key, float value)
{
	for (DefaultRecord &r : defaults)
		if (!strncmp(r.key, key, sizeof(r.key))) {
			r.value = value;
			return;
		}
	DefaultRecord r;
	snprintf(r.key, sizeof(r.key), "%s", key);
	r.value = value;
	defaults.push_back(r);
}

Status encodeModelImage(const ModelData &m, const WriteOptions &opts, image::ImageBuffer &out, Diagnostic *why)
{
	out.clear();
	const long q = m.pseudoInputs.cols(), M = m.pseudoInputs.rows(), D = m.meanWeights.cols();
	const long K = m.protoMeans.rows(), Q = m.tau.rows(), A = 2 * q;
	Status s;
	if (!(s = shape(why, "meanWeights", m.meanWeights.rows(), D, M, D, "M x D")) ||
	    !(s = shape(why, "varianceMatrix", m.varianceMatrix.rows(), m.varianceMatrix.cols(), M, M, "M x M")) ||
	    !(s = shape(why, "outputMean", m.outputMean.size(), 1, D, 1, "D")) ||
	    !(s = shape(why, "outputScale", m.outputScale.size(), 1, D, 1, "D")) ||
	    !(s = shape(why, "protoWeights", m.protoWeights.size(), 1, K, 1, "K")) ||
	    !(s = shape(why, "protoMeans", K, m.protoMeans.cols(), K, A, "K x 2q")) ||
	    !(s = shape(why, "protoCovs.size()", long(m.protoCovs.size()), 1, K, 1, "K")) ||
	    !(s = shape(why, "tau", Q, m.tau.cols(), Q, K, "Q x K")) ||
	    !(s = shape(why, "gamma", m.gamma.rows(), m.gamma.cols(), Q, K, "Q x K")) ||
	    !(s = shape(why, "initial", m.initial.size(), 1, Q, 1, "Q")))
		return s;
	if (m.defaults.size() > kCompiledLimits.maxDefaults || m.blobs.size() > kCompiledLimits.maxBlobs)
		return fail(why, Status::error(-E2BIG, "ModelData above capacity"),
			    "ModelData: %zu blobs / %zu defaults exceed %u / %u", m.blobs.size(), m.defaults.size(),
			    kCompiledLimits.maxBlobs, kCompiledLimits.maxDefaults);

	// The compiled joint table, and the subject geometry as float.
	std::vector<DofRecord> dofs(body::kNumDof);
	for (int i = 0; i < body::kNumDof; ++i) {
		const body::DofInfo &b = body::kDofs[size_t(i)];
		dofs[size_t(i)].segment = b.segment;
		dofs[size_t(i)].axis = b.axis;
		dofs[size_t(i)].sign = b.sign;
		dofs[size_t(i)].minRad = b.minRad;
		dofs[size_t(i)].maxRad = b.maxRad;
		snprintf(dofs[size_t(i)].name, sizeof(dofs[size_t(i)].name), "%s", b.name);
	}
	std::vector<SegmentRecord> segs(body::kNumSegments);
	for (int i = 0; i < body::kNumSegments; ++i) {
		const body::SegmentInfo &b = body::kSegments[size_t(i)];
		segs[size_t(i)].parent = b.parent;
		segs[size_t(i)].firstDof = b.firstDof;
		segs[size_t(i)].dofCount = b.dofCount;
		snprintf(segs[size_t(i)].name, sizeof(segs[size_t(i)].name), "%s", b.name);
	}
	std::vector<float> geo(body::BodyModelF::kFlatSize);
	m.body.cast<float>().toFlat(std::span<float, body::BodyModelF::kFlatSize>(geo.data(), geo.size()));

	std::vector<float> covs, chols;
	covs.reserve(size_t(K) * A * A);
	chols.reserve(size_t(K) * A * A);
	for (long k = 0; k < K; ++k) {
		const Eigen::MatrixXf &C = m.protoCovs[size_t(k)];
		char field[32];
		snprintf(field, sizeof(field), "protoCovs[%ld]", k);
		if (!(s = shape(why, field, C.rows(), C.cols(), A, A, "2q x 2q")))
			return s;
		Eigen::LLT<Eigen::MatrixXd> llt(C.cast<double>());
		if (llt.info() != Eigen::Success || !C.allFinite())
			return fail(why, Status::error(-EDOM, "covariance not positive definite"),
				    "ModelData::protoCovs[%ld] is not positive definite (Cholesky failed)", k);
		const Eigen::MatrixXf L = llt.matrixL().toDenseMatrix().cast<float>();
		for (float x : rowMajor(C))
			covs.push_back(x);
		for (float x : rowMajor(L))
			chols.push_back(x);
	}

	const float particles = [&] {
		for (const DefaultRecord &r : m.defaults)
			if (!strncmp(r.key, "particles", sizeof(r.key)))
				return r.value;
		return 0.0f;
	}();
	if (!(particles >= 0 && particles <= float(kCompiledLimits.maxParticles) &&
	      particles == float(uint32_t(particles))))
		return fail(why, Status::error(-EINVAL, "bad particle count"),
			    "default 'particles' = %g must be an integer in 0..%u", double(particles),
			    kCompiledLimits.maxParticles);

	image::ImageBuilder b(kSchemaId, kSchemaVersion);
	b.setProducerVersion(opts.producerVersion ? opts.producerVersion : thisVersion());
	b.setCreated(opts.createdUnixSeconds ? opts.createdUnixSeconds : uint64_t(time(nullptr)));
	b.setSourceHash(opts.sourceHash);
	b.setDim(kDimLatent, uint32_t(q));
	b.setDim(kDimPseudo, uint32_t(M));
	b.setDim(kDimFeature, uint32_t(D));
	b.setDim(kDimPrototypes, uint32_t(K));
	b.setDim(kDimStates, uint32_t(Q));
	b.setDim(kDimDofs, uint32_t(body::kNumDof));
	b.setDim(kDimSegments, uint32_t(body::kNumSegments));
	b.setDim(kDimEvalJoints, uint32_t(body::kNumEvalJoints));
	b.setDim(kDimBlobs, uint32_t(m.blobs.size()));
	b.setDim(kDimParticles, uint32_t(particles));
	b.setDim(kDimVlmmMemory, m.vlmmMaxMemory);
	b.setDim(kDimDefaults, uint32_t(m.defaults.size()));

	const float kern[4] = { m.kernel.alphaRbf, m.kernel.gamma, m.kernel.alphaBias, m.kernel.beta };
	auto addF = [&](uint32_t id, uint32_t rows, uint32_t cols, const std::vector<float> &v) {
		return b.addSection(id, ElemType::F32, rows, cols, v.data(), v.size() * sizeof(float));
	};
	const std::vector<float> ym(m.outputMean.data(), m.outputMean.data() + D);
	const std::vector<float> ys(m.outputScale.data(), m.outputScale.data() + D);
	const std::vector<float> pw(m.protoWeights.data(), m.protoWeights.data() + K);
	const std::vector<float> ini(m.initial.data(), m.initial.data() + Q);
	const std::vector<int32_t> tau = rowMajor(m.tau);
	bool ok = b.addSection(kSecKernel, ElemType::F32, 1, 4, kern, sizeof(kern)) &&
		  addF(kSecPseudoInputs, uint32_t(M), uint32_t(q), rowMajor(m.pseudoInputs)) &&
		  addF(kSecMeanWeights, uint32_t(M), uint32_t(D), rowMajor(m.meanWeights)) &&
		  addF(kSecVarMatrix, uint32_t(M), uint32_t(M), rowMajor(m.varianceMatrix)) &&
		  addF(kSecOutMean, 1, uint32_t(D), ym) && addF(kSecOutScale, 1, uint32_t(D), ys) &&
		  addF(kSecProtoWeights, 1, uint32_t(K), pw) &&
		  addF(kSecProtoMeans, uint32_t(K), uint32_t(A), rowMajor(m.protoMeans)) &&
		  addF(kSecProtoCovs, uint32_t(K), uint32_t(A * A), covs) &&
		  addF(kSecProtoChols, uint32_t(K), uint32_t(A * A), chols) &&
		  b.addSection(kSecTau, ElemType::I32, uint32_t(Q), uint32_t(K), tau.data(), tau.size() * 4) &&
		  addF(kSecGamma, uint32_t(Q), uint32_t(K), rowMajor(m.gamma)) &&
		  addF(kSecInitial, 1, uint32_t(Q), ini) &&
		  b.addSection(kSecDofs, ElemType::U8, uint32_t(dofs.size()), sizeof(DofRecord), dofs.data(),
			       dofs.size() * sizeof(DofRecord)) &&
		  b.addSection(kSecSegments, ElemType::U8, uint32_t(segs.size()), sizeof(SegmentRecord), segs.data(),
			       segs.size() * sizeof(SegmentRecord)) &&
		  addF(kSecBodyGeometry, 1, uint32_t(geo.size()), geo) &&
		  b.addSection(kSecBlobs, ElemType::U8, uint32_t(m.blobs.size()), sizeof(BlobRecord), m.blobs.data(),
			       m.blobs.size() * sizeof(BlobRecord)) &&
		  b.addSection(kSecDefaults, ElemType::U8, uint32_t(m.defaults.size()), sizeof(DefaultRecord),
			       m.defaults.data(), m.defaults.size() * sizeof(DefaultRecord));
	if (!ok)
		return fail(why, Status::error(-EINVAL, "cannot build image"),
			    "internal: section rejected by the builder");
	image::ImageBuffer img = b.finish(opts.secretKey);

	// One validation path: the writer refuses exactly what the loader would.
	ModelView v;
	Diagnostic local;
	if (!(s = parseModel(img, LoadOptions{}, v, &local)))
		return fail(why, s, "ModelData refused: %s", local.message());
	out = std::move(img);
	return Status::ok();
}

Status writeModelImage(const ModelData &data, const std::string &path, const WriteOptions &opts, Diagnostic *why)
{
	image::ImageBuffer img;
	Status s = encodeModelImage(data, opts, img, why);
	if (!s)
		return s;
	Diagnostic local;
	if (!(s = image::writeFileAtomic(path.c_str(), img, image::systemFileIo(), &local)))
		return fail(why, s, "%s", local.message());
	return Status::ok();
}

SourceHasher::SourceHasher()
{
	static_assert(sizeof(state_) >= sizeof(crypto_hash_sha256_state));
	if (sodium_init() < 0)
		abort();
	crypto_hash_sha256_init(reinterpret_cast<crypto_hash_sha256_state *>(state_));
}

void SourceHasher::update(const void *data, size_t size)
{
	crypto_hash_sha256_update(reinterpret_cast<crypto_hash_sha256_state *>(state_),
				  static_cast<const unsigned char *>(data), size);
}

bool SourceHasher::updateFile(const std::string &path, std::string *why)
{
	std::ifstream in(path, std::ios::binary);
	if (!in) {
		if (why)
			*why = path + ": cannot open for hashing";
		return false;
	}
	char buf[64 * 1024];
	while (in) {
		in.read(buf, sizeof(buf));
		update(buf, size_t(in.gcount()));
	}
	if (in.bad()) {
		if (why)
			*why = path + ": read error while hashing";
		return false;
	}
	return true;
}

std::array<uint8_t, 32> SourceHasher::finish()
{
	std::array<uint8_t, 32> out;
	crypto_hash_sha256_final(reinterpret_cast<crypto_hash_sha256_state *>(state_), out.data());
	return out;
}

} // namespace pirouette::model
