// SPDX-License-Identifier: Apache-2.0
#include "roots/model_trial.h"

#include <cerrno>
#include <cstring>

#include "pirouette/common/log.h"

namespace pirouette::firmware {

bool ModelTrial::begin(const std::string &slot, uint64_t confirmFrames, std::string *error)
{
	if (!writeTrialMark(slot, TrialMark::Started, error))
		return false;
	slot_ = slot;
	confirmFrames_ = confirmFrames;
	state_ = State::Trial;
	PLOG(Image, Info, "model: %s on trial: confirmed after %llu good frame sets", slot.c_str(),
	     (unsigned long long)confirmFrames);
	return true;
}

void ModelTrial::tick(uint64_t goodFrames)
{
	if (state_ != State::Trial || goodFrames < confirmFrames_)
		return;
	clearTrialMark(slot_);
	state_ = State::Confirmed;
	PLOG(Image, Info, "model: %s confirmed after %llu good frame sets", slot_.c_str(),
	     (unsigned long long)goodFrames);
}

void ModelTrial::end()
{
	if (state_ != State::Trial)
		return;
	std::string error;
	if (!writeTrialMark(slot_, TrialMark::Installed, &error))
		PLOG(Image, Warn, "model: %s", error.c_str());
	state_ = State::None;
}

bool rejectSlot(const std::string &slot, std::string *error)
{
	const std::string to = rejectedPath(slot);
	if (std::rename(slot.c_str(), to.c_str()) != 0) {
		if (error)
			*error = "cannot move the rejected image " + slot + " aside to " + to + ": " + strerror(errno);
		return false;
	}
	clearTrialMark(slot);
	PLOG(Image, Warn, "model: %s rejected (moved to %s); running on the other slot", slot.c_str(), to.c_str());
	return true;
}

} // namespace pirouette::firmware
