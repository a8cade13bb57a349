// SPDX-License-Identifier: Apache-2.0
#pragma once

// An exception's text as one line in our words, for error messages at
// parser boundaries: cv::Exception::what() is OpenCV's own two-line
// "OpenCV(4.x) file.cpp:N: error: (-5:Bad argument) text in function 'f'\n";
// its err member is the text alone. Other exceptions keep what(), with
// newlines folded.

#include <exception>
#include <string>

#include <opencv2/core.hpp>

namespace pirouette::common {

inline std::string exceptionText(const std::exception &e)
{
	const auto *cv = dynamic_cast<const cv::Exception *>(&e);
	std::string r = cv && !cv->err.empty() ? cv->err : std::string(e.what());
	while (!r.empty() && (r.back() == '\n' || r.back() == ' '))
		r.pop_back();
	for (char &ch : r)
		if (ch == '\n')
			ch = ' ';
	return r;
}

} // namespace pirouette::common
