#include "p3/dds/spdp_serial.h"

#include <fastdds/rtps/transport/ChainingTransport.h>
#include <fastdds/rtps/transport/ChainingTransportDescriptor.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>

#include <algorithm>
#include <atomic>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <memory>
#include <mutex>

namespace p3::dds {
namespace {

namespace frtps = eprosima::fastdds::rtps;
using eprosima::fastrtps::rtps::Locator_t;
using eprosima::fastrtps::rtps::octet;

std::recursive_mutex g_spdp_mutex;  // recursive: a nested receive on one thread cannot deadlock
std::atomic<uint64_t> g_spdp_serialized{0};

// ChainingTransportDescriptor is abstract; the wrapper is built from it, never through it.
struct ChainDescriptor : frtps::ChainingTransportDescriptor {
  using ChainingTransportDescriptor::ChainingTransportDescriptor;
  frtps::TransportInterface* create_transport() const override { return nullptr; }
};

// Passes everything through; only the reception of SPDP datagrams takes the mutex.
class SpdpSerialTransport : public frtps::ChainingTransport {
 public:
  explicit SpdpSerialTransport(const frtps::ChainingTransportDescriptor& d)
      : ChainingTransport(d) {}
  frtps::TransportDescriptorInterface* get_configuration() override {
    return low_level_transport_->get_configuration();
  }
  bool send(eprosima::fastrtps::rtps::SenderResource* low, const octet* buf, uint32_t size,
            frtps::LocatorsIterator* begin, frtps::LocatorsIterator* end,
            const std::chrono::steady_clock::time_point& timeout) override {
    return low->send(buf, size, begin, end, timeout);
  }
  void receive(frtps::TransportReceiverInterface* next, const octet* buf, uint32_t size,
               const Locator_t& local, const Locator_t& remote) override {
    if (!HasSpdpData(buf, size)) {
      next->OnDataReceived(buf, size, local, remote);
      return;
    }
    std::lock_guard<std::recursive_mutex> lock(g_spdp_mutex);
    ++g_spdp_serialized;
    next->OnDataReceived(buf, size, local, remote);
  }
};

// A UDPv4 descriptor (Fast DDS still sees the kind) whose transport is the serializing
// wrapper around a transport made from a plain copy.
struct SpdpSerialUdpDescriptor : frtps::UDPv4TransportDescriptor {
  explicit SpdpSerialUdpDescriptor(const frtps::UDPv4TransportDescriptor& base)
      : UDPv4TransportDescriptor(base) {}
  frtps::TransportInterface* create_transport() const override {
    const ChainDescriptor chain(std::make_shared<frtps::UDPv4TransportDescriptor>(
        static_cast<const frtps::UDPv4TransportDescriptor&>(*this)));
    return new SpdpSerialTransport(chain);
  }
};

bool WrapUdp(std::shared_ptr<frtps::TransportDescriptorInterface>* d) {
  if (dynamic_cast<const SpdpSerialUdpDescriptor*>(d->get())) return false;  // done already
  const auto* udp = dynamic_cast<const frtps::UDPv4TransportDescriptor*>(d->get());
  if (!udp) return false;
  *d = std::make_shared<SpdpSerialUdpDescriptor>(*udp);
  return true;
}

}  // namespace

bool HasSpdpData(const uint8_t* msg, size_t size) {
  constexpr size_t kHeader = 20;  // "RTPS", version, vendor, GUID prefix
  if (size < kHeader || msg[0] != 'R' || msg[1] != 'T' || msg[2] != 'P' || msg[3] != 'S') {
    return false;
  }
  size_t i = kHeader;
  while (i + 4 <= size) {
    const uint8_t id = msg[i];
    const bool little = msg[i + 1] & 1;
    const size_t len = little ? msg[i + 2] | (msg[i + 3] << 8) : (msg[i + 2] << 8) | msg[i + 3];
    const size_t body = i + 4;
    if (id == 0x33) return false;  // SRTPS_PREFIX: protected, never a first discovery
    // DATA (0x15) / DATA_FRAG (0x16): extraFlags, octetsToInlineQos, readerId, writerId.
    if ((id == 0x15 || id == 0x16) && body + 12 <= size && msg[body + 8] == 0x00 &&
        msg[body + 9] == 0x01 && msg[body + 10] == 0x00 && msg[body + 11] == 0xc2) {
      return true;
    }
    if (len == 0) break;  // the last submessage runs to the end of the message
    i = body + len;
  }
  return false;
}

uint64_t SpdpSerializedCount() { return g_spdp_serialized.load(); }

int SerializeSpdpReception(eprosima::fastdds::dds::DomainParticipantQos* qos, int* shm_removed) {
  auto& transports = qos->transport().user_transports;
  // Shared memory cannot be wrapped (measured: a wrapped SHM transport made 59 of 60 secured
  // joins miss the 8 s deadline) and would be a receive thread outside the mutex: removed.
  const size_t before = transports.size();
  transports.erase(std::remove_if(transports.begin(), transports.end(),
                                  [](const auto& d) {
                                    return dynamic_cast<const frtps::SharedMemTransportDescriptor*>(
                                               d.get()) != nullptr;
                                  }),
                   transports.end());
  if (shm_removed) *shm_removed = static_cast<int>(before - transports.size());
  int wrapped = 0;
  for (auto& d : transports) wrapped += WrapUdp(&d) ? 1 : 0;
  return wrapped;
}

}  // namespace p3::dds
