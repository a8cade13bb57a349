// SPDX-License-Identifier: Apache-2.0
// `pirouette train CONFIG.yaml --out DIR`: the motion-model learning pipeline
// (paper §4–5, docs/learning.md). `pirouette train --bench CSV`: the GPLVM
// side-by-side benchmark on a plain matrix (docs/learning.md, "Speed").
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "pirouette/common/path_message.h"
#include "pirouette/learn/heldout.h"
#include "pirouette/learn/pipeline.h"

#include "cli/command.h"

namespace {

const char kUsage[] =
	"usage: pirouette train CONFIG.yaml --out DIR   (progress on stderr)\n"
	"       pirouette train --bench MATRIX.csv [--q 4] [--m 100] [--iterations 0 (N <= 1000) or 500]\n"
	"                       [--polish 300] [--full-gp-max-n 1000] [--bc-gamma-scale 2]\n"
	"                       [--bc-precondition 1] [--bc-ridge 0.1]\n"
	"                       [--scaling global|per_dim] [--threads 1] [--jitter 1e-6] [--select]\n";

// A usage error: one line, exit 2.
int usage(const std::string &what)
{
	std::fprintf(stderr, "pirouette train: %s (see `pirouette train --help`)\n", what.c_str());
	return 2;
}

int runBench(int argc, char **argv)
{
	std::string csv;
	bool select = false;
	pirouette::learn::GplvmOptions o;
	o.latentDim = 4;
	// The bench defaults (docs/learning.md, "GPy side-by-side"): chosen with
	// --select on the training rows of the four shared matrices.
	// q = 4 (GPy's reference uses 3; 4 was better on every --select figure).
	// Exact GP (FullGpObjective) from the PCA start when the training rows
	// are at most fullGpMaxN, else 500 DTC iterations with M = 100 first; the
	// back-constraint preconditioned (Z = L^T A, L L^T = K_bc + 0.1 I).
	o.numInducing = 100;
	o.maxIterations = -1; // set after reading the matrix unless --iterations
	o.polishIterations = 300;
	o.bcGammaScale = 2.0;
	o.bcPrecondition = true;
	o.bcRidge = 0.1;
	o.threads = 1;
	for (int i = 1; i < argc; ++i) {
		const std::string a = argv[i];
		auto next = [&]() -> const char * {
			return i + 1 < argc ? argv[++i] : nullptr;
		};
		const char *v = nullptr;
		if (a == "--bench" && (v = next()))
			csv = v;
		else if (a == "--q" && (v = next()))
			o.latentDim = std::atoi(v);
		else if (a == "--m" && (v = next()))
			o.numInducing = std::atoi(v);
		else if (a == "--iterations" && (v = next()))
			o.maxIterations = std::atoi(v);
		else if (a == "--bc-gamma-scale" && (v = next()))
			o.bcGammaScale = std::atof(v);
		else if (a == "--polish" && (v = next()))
			o.polishIterations = std::atoi(v);
		else if (a == "--full-gp-max-n" && (v = next()))
			o.fullGpMaxN = std::atoi(v);
		else if (a == "--init-bias" && (v = next()))
			o.initKernel.bias = std::atof(v);
		else if (a == "--init-beta" && (v = next()))
			o.initKernel.beta = std::atof(v);
		else if (a == "--bc-ridge" && (v = next()))
			o.bcRidge = std::atof(v);
		else if (a == "--bc-precondition" && (v = next()))
			o.bcPrecondition = std::atoi(v) != 0;
		else if (a == "--select")
			select = true;
		else if (a == "--jitter" && (v = next()))
			o.jitter = std::atof(v);
		else if (a == "--threads" && (v = next()))
			o.threads = std::atoi(v);
		else if (a == "--scaling" && (v = next()))
			o.scaling = std::strcmp(v, "per_dim") == 0 ? pirouette::learn::OutputScaling::PerDimension
								   : pirouette::learn::OutputScaling::Global;
		else
			return usage((a.size() > 1 && a[0] == '-' && !v ? "unknown option or missing value: "
									: "unexpected argument: ") +
				     a);
	}
	if (csv.empty())
		return usage("--bench needs MATRIX.csv");
	try {
		Eigen::MatrixXd Y = pirouette::learn::readCsvMatrix(csv);
		if (select) {
			// Model selection without the reported rows: drop the held-out
			// rows (i % 10 == 0) and run the same split on what remains.
			std::vector<Eigen::Index> keep;
			for (Eigen::Index i = 0; i < Y.rows(); ++i)
				if (i % 10 != 0)
					keep.push_back(i);
			Y = Eigen::MatrixXd(Y(keep, Eigen::all));
			std::printf("--select: %ld training rows only (rows i %% 10 == 0 removed)\n", long(Y.rows()));
		}
		if (o.maxIterations < 0) {
			const Eigen::Index nTrain = Y.rows() - (Y.rows() + 9) / 10;
			o.maxIterations = nTrain <= o.fullGpMaxN && o.polishIterations > 0 ? 0 : 500;
		}
		std::printf("matrix %s: %ld x %ld, q=%d M=%d iterations=%d\n", csv.c_str(), long(Y.rows()),
			    long(Y.cols()), o.latentDim, o.numInducing, o.maxIterations);
		const std::clock_t c0 = std::clock();
		const auto r = pirouette::learn::heldoutBenchmark(Y, o, 10, [](int it, double f) {
			if (it % 100 == 0)
				std::fprintf(stderr, "  iteration %d objective %.3f\n", it, f);
		});
		const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
		std::printf(
			"train (90%% rows): %.2f s wall, %.2f s cpu incl. held-out fit (training %.2f s, fit %.2f s); "
			"%d DTC + %d full-GP iterations, %d evaluations, stop: %s, final |gradient|_inf %.3g, %d line-search restarts, "
			"%d pseudo-inputs re-seeded, objective %.3f\n"
			"held-out RMSE (10%% rows): back-mapping %.3f, least-squares latent %.3f, training rows %.3f "
			"(units of the matrix)\n",
			r.trainSeconds, cpu, r.trainCpuSeconds, r.fitCpuSeconds, r.iterations, r.polishIterations,
			r.evaluations, r.stopReason.c_str(), r.gradInfNorm, r.restarts, r.reseeds, r.finalObjective,
			r.rmseBackMap, r.rmseFitted, r.rmseTrain);
		return 0;
	} catch (const std::exception &e) {
		std::fprintf(stderr, "pirouette train: %s\n", e.what());
		return 1;
	}
}

int runTrain(int argc, char **argv)
{
	if (pirouette::cli::wantsHelp(argc, argv, 1)) {
		std::fputs(kUsage, stdout);
		return 0;
	}
	if (argc >= 2 && std::strcmp(argv[1], "--bench") == 0)
		return runBench(argc, argv);
	std::string config, out;
	for (int i = 1; i < argc; ++i) {
		if (std::strcmp(argv[i], "--out") == 0 && i + 1 < argc)
			out = argv[++i];
		else if (argv[i][0] != '-' && config.empty())
			config = argv[i];
		else if (argv[i][0] == '-')
			return usage(std::strcmp(argv[i], "--out") == 0 ? std::string("--out needs a value")
									: std::string("unknown option ") + argv[i]);
		else
			return usage(std::string("unexpected argument ") + argv[i]);
	}
	if (config.empty() || out.empty())
		return usage(config.empty() ? "missing CONFIG.yaml" : "--out DIR is required");
	if (::access(config.c_str(), R_OK) != 0) {
		std::fprintf(stderr, "pirouette train: %s: %s\n", pirouette::common::pathForMessage(config).c_str(),
			     std::strerror(errno));
		return 1;
	}
	try {
		// Parsed and validated up front: a bad config fails before any work.
		const pirouette::learn::TrainConfig c = pirouette::learn::loadTrainConfig(config);
		const auto rep = pirouette::learn::runTraining(c, out, std::cerr); // progress on stderr
		std::printf("wrote %s/model.bin, report.json, report.md: %d prototypes, %d VLMM states, "
			    "held-out RMSE %.4f rad, %.1f s (cpu %.1f s)\n",
			    out.c_str(), rep.prototypes, rep.vlmmStates, rep.heldoutRmseRad, rep.trainSeconds,
			    rep.trainCpuSeconds);
		return 0;
	} catch (const std::exception &e) {
		std::fprintf(stderr, "pirouette train: %s\n", e.what());
		return 1;
	}
}

const pirouette::cli::Registrar kReg{ { "train", "learn a motion model (GPLVM, prototypes, VLMM) from mocap clips",
					runTrain } };

} // namespace
