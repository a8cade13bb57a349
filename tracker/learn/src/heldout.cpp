// SPDX-License-Identifier: Apache-2.0
#include "pirouette/learn/heldout.h"

#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace pirouette::learn {

Eigen::MatrixXd readCsvMatrix(const std::string &path)
{
	std::ifstream in(path);
	if (!in)
		throw std::runtime_error(path + ": cannot open");
	std::vector<std::vector<double>> rows;
	std::string line;
	int lineNo = 0;
	while (std::getline(in, line)) {
		++lineNo;
		if (line.empty() || line == "\r")
			continue;
		std::vector<double> r;
		std::stringstream ss(line);
		std::string cell;
		while (std::getline(ss, cell, ',')) {
			char *end = nullptr;
			const double v = std::strtod(cell.c_str(), &end);
			if (end == cell.c_str())
				throw std::runtime_error(path + ":" + std::to_string(lineNo) +
							 ": expected a number, got '" + cell + "'");
			r.push_back(v);
		}
		if (!rows.empty() && r.size() != rows.front().size())
			throw std::runtime_error(path + ":" + std::to_string(lineNo) + ": expected " +
						 std::to_string(rows.front().size()) + " columns, got " +
						 std::to_string(r.size()));
		rows.push_back(std::move(r));
	}
	if (rows.empty())
		throw std::runtime_error(path + ": no rows");
	Eigen::MatrixXd m(rows.size(), rows.front().size());
	for (size_t i = 0; i < rows.size(); ++i)
		for (size_t j = 0; j < rows[i].size(); ++j)
			m(i, j) = rows[i][j];
	return m;
}

HeldoutResult heldoutBenchmark(const Eigen::MatrixXd &Y, const GplvmOptions &options, int every,
			       const GplvmProgress &progress)
{
	std::vector<Eigen::Index> train, test;
	for (Eigen::Index i = 0; i < Y.rows(); ++i)
		(i % every == 0 ? test : train).push_back(i);
	const Eigen::MatrixXd Ytr = Y(train, Eigen::all), Yte = Y(test, Eigen::all);
	HeldoutResult r;
	const auto t0 = std::chrono::steady_clock::now();
	const std::clock_t c0 = std::clock();
	const GplvmModel model = trainGplvm(Ytr, options, progress);
	r.trainSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
	const std::clock_t c1 = std::clock();
	r.trainCpuSeconds = static_cast<double>(c1 - c0) / CLOCKS_PER_SEC;
	r.iterations = model.iterations;
	r.polishIterations = model.polishIterations;
	r.evaluations = model.evaluations;
	r.restarts = model.restarts;
	r.reseeds = model.reseeds;
	r.gradInfNorm = model.gradInfNorm;
	r.finalObjective = model.objectiveTrace.empty() ? 0 : model.objectiveTrace.back();
	r.stopReason = model.stopReason;
	const Eigen::MatrixXd Xb = model.backMap(Yte);
	const Eigen::MatrixXd Pb = model.predictMean(Xb);
	Eigen::MatrixXd Xf = Xb;
	for (Eigen::Index i = 0; i < Yte.rows(); ++i)
		Xf.row(i) = model.fitLatent(Yte.row(i).transpose(), Xb.row(i).transpose()).transpose();
	const Eigen::MatrixXd Pf = model.predictMean(Xf);
	r.fitCpuSeconds = static_cast<double>(std::clock() - c1) / CLOCKS_PER_SEC;
	const double cells = static_cast<double>(Yte.size());
	r.rmseBackMap = std::sqrt((Pb - Yte).squaredNorm() / cells);
	r.rmseFitted = std::sqrt((Pf - Yte).squaredNorm() / cells);
	r.rmseTrain = std::sqrt((model.predictMean(model.X) - Ytr).squaredNorm() / static_cast<double>(Ytr.size()));
	return r;
}

} // namespace pirouette::learn
