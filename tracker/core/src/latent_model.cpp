// SPDX-License-Identifier: Apache-2.0
#include "pirouette/core/latent_model.h"

#include "pirouette/common/log.h"
#include "pirouette/core/limits.h"

namespace pirouette::core {

#define CHECK_MODEL(cond, msg)                                                                                         \
	do {                                                                                                           \
		if (!(cond)) {                                                                                         \
			PLOG(Tracker, Error, "model rejected: %s", msg);                                               \
			return Status::error(-EINVAL, msg);                                                            \
		}                                                                                                      \
	} while (0)

Status validate(const LatentModel &m)
{
	const GpPredictorView &gp = m.gp;
	CHECK_MODEL(gp.latentDim >= 1 && gp.latentDim <= kMaxLatentDim,
		    "latent dimension q out of range 1..kMaxLatentDim");
	CHECK_MODEL(gp.pseudoCount >= 1 && gp.pseudoCount <= kMaxPseudoInputs,
		    "pseudo-input count M out of range 1..kMaxPseudoInputs");
	CHECK_MODEL(gp.featureDim >= 1 && gp.featureDim <= kMaxFeatureDim,
		    "feature dimension D out of range 1..kMaxFeatureDim");
	CHECK_MODEL(gp.pseudoInputs && gp.meanWeights, "GP pseudo-inputs or mean weights missing");
	CHECK_MODEL(gp.gamma > 0.f && gp.alphaRbf > 0.f, "GP kernel hyperparameters must be positive");

	const FeatureLayout &l = m.layout;
	CHECK_MODEL(l.thetaCount >= 1 && l.thetaCount <= kMaxJointAngles,
		    "joint angle count out of range 1..kMaxJointAngles");
	CHECK_MODEL(l.thetaOffset >= 0 && l.thetaOffset + l.thetaCount <= gp.featureDim,
		    "joint angles outside the feature vector");
	CHECK_MODEL(l.expMapOffset >= 0 && l.expMapOffset + 3 <= gp.featureDim,
		    "exp(q_dot) outside the feature vector");

	const PrototypeView &p = m.prototypes;
	CHECK_MODEL(p.count >= 1 && p.count <= kMaxPrototypes, "prototype count K out of range 1..kMaxPrototypes");
	CHECK_MODEL(p.dim == 2 * gp.latentDim, "prototype dimension must be 2q (augmented latent space)");
	CHECK_MODEL(p.means && p.chol, "prototype means or Cholesky factors missing");

	const PfsaView &a = m.pfsa;
	CHECK_MODEL(a.states >= 1 && a.states <= kMaxVlmmStates, "VLMM state count out of range 1..kMaxVlmmStates");
	CHECK_MODEL(a.symbols == p.count, "PFSA alphabet size must equal the prototype count");
	CHECK_MODEL(a.tau && a.gamma && a.initial, "PFSA tau, gamma or s missing");
	float sMass = 0.f;
	for (int i = 0; i < a.states; ++i) {
		CHECK_MODEL(a.initial[i] >= 0.f, "PFSA s has a negative entry");
		sMass += a.initial[i];
	}
	CHECK_MODEL(sMass > 0.f, "PFSA s has no mass");
	for (int i = 0; i < a.states * a.symbols; ++i) {
		CHECK_MODEL(a.gamma[i] >= 0.f, "PFSA gamma has a negative entry");
		CHECK_MODEL(a.tau[i] >= -1 && a.tau[i] < a.states, "PFSA tau points outside Q");
	}
	return Status::ok();
}

} // namespace pirouette::core
