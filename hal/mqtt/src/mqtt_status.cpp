// SPDX-License-Identifier: Apache-2.0
#include "pirouette/hal/mqtt/mqtt_status.h"

#include <mosquitto.h>

#include <chrono>
#include <cstring>
#include <mutex>

#include "pirouette/common/log.h"

namespace pirouette::mqtt {

namespace {

std::once_flag gLibInit;

bool validBoxId(const std::string &id)
{
	if (id.empty() || id.size() > 32)
		return false;
	for (char c : id)
		if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
		      c == '-'))
			return false;
	return true;
}

} // namespace

MqttStatusSink::~MqttStatusSink()
{
	stopThread();
	if (m_)
		mosquitto_destroy(m_);
}

void MqttStatusSink::stopThread()
{
	{
		std::lock_guard<std::mutex> lock(mutex_);
		stop_ = true;
	}
	wake_.notify_all();
	if (thread_.joinable())
		thread_.join();
}

// Connects, runs the network loop, and on any loss (or a failed first
// connect) waits 1, 2, 4 ... 30 s before trying again; the wait ends early
// when the sink is closed.
void MqttStatusSink::networkLoop(bool haveConnection)
{
	int delayS = 1;
	for (;;) {
		{
			std::lock_guard<std::mutex> lock(mutex_);
			if (stop_)
				return;
		}
		if (!haveConnection) {
			if (mosquitto_reconnect(m_) == MOSQ_ERR_SUCCESS) {
				haveConnection = true;
				delayS = 1;
			} else {
				std::unique_lock<std::mutex> lock(mutex_);
				wake_.wait_for(lock, std::chrono::seconds(delayS), [&] { return stop_; });
				delayS = delayS * 2 > 30 ? 30 : delayS * 2;
				continue;
			}
		}
		if (mosquitto_loop(m_, 100, 1) != MOSQ_ERR_SUCCESS) {
			haveConnection = false;
			if (connected_.exchange(false))
				counters_.disconnects.fetch_add(1);
		}
	}
}

Status MqttStatusSink::init(const MqttConfig &config, std::string *error)
{
	auto fail = [&](const std::string &what) {
		if (error)
			*error = what;
		return Status::error(-EINVAL, "mqtt: bad configuration");
	};
	if (m_)
		return fail("mqtt: already initialised");
	if (!validBoxId(config.boxId))
		return fail("mqtt.box_id: expected 1-32 characters of [A-Za-z0-9_-] (one topic level), got '" +
			    config.boxId + "'");
	if (config.host.empty())
		return fail("mqtt.host: expected the broker's host name or address");
	if (config.port < 1 || config.port > 65535)
		return fail("mqtt.port: expected 1..65535, got " + std::to_string(config.port));
	if (config.keepaliveS < 5 || config.keepaliveS > 600)
		return fail("mqtt.keepalive_s: expected 5..600, got " + std::to_string(config.keepaliveS));
	config_ = config;
	statusTopic_ = "pirouette/" + config.boxId + "/status";
	commandTopic_ = "pirouette/" + config.boxId + "/cmd";

	std::call_once(gLibInit, [] { mosquitto_lib_init(); });
	const std::string clientId = "pirouette-" + config.boxId;
	m_ = mosquitto_new(clientId.c_str(), true, this);
	if (!m_)
		return Status::error(-ENOMEM, "mqtt: mosquitto_new failed");
	mosquitto_connect_callback_set(m_, &MqttStatusSink::onConnect);
	mosquitto_disconnect_callback_set(m_, &MqttStatusSink::onDisconnect);
	mosquitto_message_callback_set(m_, &MqttStatusSink::onMessage);
	mosquitto_threaded_set(m_, true); // publish() from the status thread, the loop on ours
	static const char kOffline[] = "offline";
	int rc = mosquitto_will_set(m_, statusTopic_.c_str(), sizeof(kOffline) - 1, kOffline, 1, true);
	if (rc == MOSQ_ERR_SUCCESS && !config.username.empty())
		rc = mosquitto_username_pw_set(m_, config.username.c_str(),
					       config.password.empty() ? nullptr : config.password.c_str());
	if (rc != MOSQ_ERR_SUCCESS)
		return fail(std::string("mqtt: ") + mosquitto_strerror(rc));
	// An unreachable broker at start is retried by the network thread
	// (logged once here), not an error of the box.
	rc = mosquitto_connect_async(m_, config.host.c_str(), config.port, config.keepaliveS);
	if (rc != MOSQ_ERR_SUCCESS)
		PLOG(Udp, Warn, "mqtt: broker %s:%d not reachable yet (%s); retrying in the background",
		     config.host.c_str(), config.port,
		     rc == MOSQ_ERR_ERRNO ? std::strerror(errno) : mosquitto_strerror(rc));
	stop_ = false;
	thread_ = std::thread([this, ok = rc == MOSQ_ERR_SUCCESS] { networkLoop(ok); });
	return Status::ok();
}

void MqttStatusSink::onConnect(mosquitto *m, void *self, int rc)
{
	auto *s = static_cast<MqttStatusSink *>(self);
	if (rc != 0) {
		PLOG(Udp, Warn, "mqtt: broker refused the connection: %s", mosquitto_connack_string(rc));
		return;
	}
	s->connected_.store(true);
	s->counters_.connects.fetch_add(1);
	mosquitto_subscribe(m, nullptr, s->commandTopic_.c_str(), 1);
}

void MqttStatusSink::onDisconnect(mosquitto *, void *self, int)
{
	auto *s = static_cast<MqttStatusSink *>(self);
	if (s->connected_.exchange(false))
		s->counters_.disconnects.fetch_add(1);
}

void MqttStatusSink::onMessage(mosquitto *, void *self, const mosquitto_message *msg)
{
	auto *s = static_cast<MqttStatusSink *>(self);
	if (!msg || !msg->topic || s->commandTopic_ != msg->topic)
		return;
	const char *p = static_cast<const char *>(msg->payload);
	auto is = [&](const char *word) {
		const size_t n = std::strlen(word);
		return msg->payloadlen >= 0 && static_cast<size_t>(msg->payloadlen) == n &&
		       std::memcmp(p, word, n) == 0;
	};
	Command c = is("relearn-background") ? Command::RelearnBackground
		    : is("status")           ? Command::PublishStatus
					     : Command::Unknown;
	s->counters_.commands.fetch_add(1);
	if (c == Command::Unknown) {
		s->counters_.unknownCommands.fetch_add(1);
		return;
	}
	const unsigned h = s->head_.load(std::memory_order_relaxed);
	if (h - s->tail_.load(std::memory_order_acquire) >= kCommands) {
		s->counters_.commandsDropped.fetch_add(1);
		return;
	}
	s->commands_[h % kCommands] = c;
	s->head_.store(h + 1, std::memory_order_release);
}

Command MqttStatusSink::pollCommand()
{
	const unsigned t = tail_.load(std::memory_order_relaxed);
	if (t == head_.load(std::memory_order_acquire))
		return Command::None;
	const Command c = commands_[t % kCommands];
	tail_.store(t + 1, std::memory_order_release);
	return c;
}

Status MqttStatusSink::publish(const hal::StatusRecord &r)
{
	if (!m_)
		return Status::error(-ENOTCONN, "mqtt: not initialised");
	const int n = hal::formatStatusJson(r, config_.boxId.c_str(), json_, sizeof(json_));
	if (n < 0) {
		counters_.publishErrors.fetch_add(1);
		return Status::error(-EMSGSIZE, "mqtt: status record does not fit its buffer");
	}
	if (!connected_.load()) {
		counters_.publishErrors.fetch_add(1);
		return Status::error(-ENOTCONN, "mqtt: not connected to the broker");
	}
	const int rc = mosquitto_publish(m_, nullptr, statusTopic_.c_str(), n, json_, 1, true);
	if (rc != MOSQ_ERR_SUCCESS) {
		counters_.publishErrors.fetch_add(1);
		return Status::error(-EIO, "mqtt: publish failed");
	}
	counters_.published.fetch_add(1);
	return Status::ok();
}

void MqttStatusSink::close()
{
	if (!m_)
		return;
	if (connected_.load()) {
		static const char kOffline[] = "offline";
		int mid = 0;
		mosquitto_publish(m_, &mid, statusTopic_.c_str(), sizeof(kOffline) - 1, kOffline, 1, true);
	}
	mosquitto_disconnect(m_);
	// Let the loop write the "offline" and the DISCONNECT (it ends the loop).
	for (int i = 0; i < 50 && connected_.load(); ++i)
		std::this_thread::sleep_for(std::chrono::milliseconds(20));
	stopThread();
	mosquitto_destroy(m_);
	m_ = nullptr;
	connected_.store(false);
}

} // namespace pirouette::mqtt
