// SPDX-License-Identifier: Apache-2.0
#pragma once

// Fleet status over MQTT (libmosquitto) to an existing broker:
//   pirouette/<box-id>/status   retained JSON (hal::formatStatusJson), and the
//                               last will "offline" (retained) for a box that
//                               vanishes without saying goodbye;
//   pirouette/<box-id>/cmd      commands from the operator (see Command).
// The sink runs libmosquitto's network loop on a thread of its own, which
// (re)connects with back-off (1 s doubling to 30 s) -- also when the broker
// is down at start; publish() formats into a
// member buffer and hands it over (libmosquitto copies it on its side), so
// the caller -- the 1 Hz status thread, never the frame loop -- does not
// allocate. States: Closed -> Connecting -> Connected <-> Disconnected.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "pirouette/common/status.h"
#include "pirouette/hal/status.h"

struct mosquitto;
struct mosquitto_message;

namespace pirouette::mqtt {

struct MqttConfig {
	std::string host = "127.0.0.1";
	int port = 1883;
	std::string boxId;              // [A-Za-z0-9_-]{1,32}: the topic level
	std::string username, password; // empty: anonymous
	int keepaliveS = 10;            // the broker publishes the will ~1.5 keepalives after a box vanishes
};

enum class Command : uint8_t {
	None = 0,
	RelearnBackground, // "relearn-background"
	PublishStatus,     // "status": publish the record now
	Unknown,           // anything else (counted, ignored)
};

struct MqttCounters {
	std::atomic<uint64_t> published{ 0 }, publishErrors{ 0 }, connects{ 0 }, disconnects{ 0 };
	std::atomic<uint64_t> commands{ 0 }, unknownCommands{ 0 }, commandsDropped{ 0 };
};

class MqttStatusSink
{
public:
	MqttStatusSink() = default;
	~MqttStatusSink();
	MqttStatusSink(const MqttStatusSink &) = delete;
	MqttStatusSink &operator=(const MqttStatusSink &) = delete;

	// Validates the config, sets the will, starts connecting (asynchronously:
	// a broker that is down at start is retried, not an error).
	Status init(const MqttConfig &config, std::string *error);
	Status publish(const hal::StatusRecord &r);
	// The oldest waiting command, or Command::None.
	Command pollCommand();
	bool connected() const { return connected_.load(); }
	const MqttCounters &counters() const { return counters_; }
	// Publishes "offline" (retained) and disconnects cleanly; the will is
	// only for abnormal ends.
	void close();

	const std::string &statusTopic() const { return statusTopic_; }
	const std::string &commandTopic() const { return commandTopic_; }

private:
	static void onConnect(mosquitto *m, void *self, int rc);
	static void onDisconnect(mosquitto *m, void *self, int rc);
	static void onMessage(mosquitto *m, void *self, const mosquitto_message *msg);
	void networkLoop(bool haveConnection);
	void stopThread();

	mosquitto *m_ = nullptr;
	MqttConfig config_{};
	std::string statusTopic_, commandTopic_;
	std::atomic<bool> connected_{ false };
	std::thread thread_;
	std::mutex mutex_;
	std::condition_variable wake_;
	bool stop_ = false; // under mutex_
	MqttCounters counters_{};
	// Commands: single producer (libmosquitto's thread), single consumer.
	static constexpr unsigned kCommands = 16;
	Command commands_[kCommands]{};
	std::atomic<unsigned> head_{ 0 }, tail_{ 0 };
	char json_[hal::kStatusJsonMax] = {};
};

} // namespace pirouette::mqtt
