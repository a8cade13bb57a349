// SPDX-License-Identifier: Apache-2.0
#include "pirouette/model/model.h"

namespace pirouette::model {

// Distinct, exactly representable numbers so a round trip can compare with ==.
ModelData exampleModel(int M)
{
	const int q = 2, D = body::kNumFeatures, K = 2, Q = 3, A = 2 * q;
	ModelData m;
	m.kernel = { 1.5f, 0.75f, 0.125f, 200.0f };
	m.pseudoInputs.resize(M, q);
	m.meanWeights.resize(M, D);
	m.varianceMatrix.resize(M, M);
	for (int i = 0; i < M; ++i) {
		for (int j = 0; j < q; ++j)
			m.pseudoInputs(i, j) = 0.25f * float(i) - 0.5f * float(j);
		for (int j = 0; j < D; ++j)
			m.meanWeights(i, j) = float(i * D + j) / 64.0f - 1.0f;
		for (int j = 0; j < M; ++j)
			m.varianceMatrix(i, j) = i == j ? 2.0f : 0.0625f * float(i + j);
	}
	m.outputMean.resize(D);
	m.outputScale.resize(D);
	for (int j = 0; j < D; ++j) {
		m.outputMean(j) = 0.03125f * float(j);
		m.outputScale(j) = 1.0f + 0.5f * float(j % 3);
	}
	m.protoWeights.resize(K);
	m.protoWeights << 0.25f, 0.75f;
	m.protoMeans.resize(K, A);
	for (int k = 0; k < K; ++k)
		for (int j = 0; j < A; ++j)
			m.protoMeans(k, j) = float(k) - 0.125f * float(j);
	for (int k = 0; k < K; ++k) {
		Eigen::MatrixXf C = Eigen::MatrixXf::Identity(A, A) * (0.5f + float(k));
		C(0, 1) = C(1, 0) = 0.125f;
		m.protoCovs.push_back(C);
	}
	m.tau.resize(Q, K);
	m.tau << 1, 2, 0, -1, 2, 0;
	m.gamma.resize(Q, K);
	m.gamma << 0.5f, 0.5f, 1.0f, 0.0f, 0.25f, 0.75f;
	m.initial.resize(Q);
	m.initial << 0.5f, 0.25f, 0.25f;
	m.vlmmMaxMemory = 3;
	for (int b = 0; b < 3; ++b) {
		BlobRecord r;
		r.bone = b * 4;
		r.mean[0] = 10.0f * float(b);
		r.mean[1] = -20.0f;
		r.mean[2] = 5.0f;
		r.cov[0] = 400.0f; // xx xy xz yy yz zz
		r.cov[1] = 10.0f;
		r.cov[3] = 300.0f;
		r.cov[5] = 200.0f;
		r.colour[0] = 0.5f;
		r.colour[1] = 0.25f;
		r.colour[2] = 0.125f;
		r.colourVar = 0.01f;
		r.weight = 1.0f / 3.0f;
		m.blobs.push_back(r);
	}
	m.setDefault("particles", 200);
	m.setDefault("lambda", 0.5f);
	m.setDefault("root_pos_noise_mm", 20);
	return m;
}

} // namespace pirouette::model
