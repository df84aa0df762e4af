#pragma once

#include <cstddef>
#include <cstdint>

namespace eprosima::fastdds::dds {
class DomainParticipantQos;
}

namespace p3::dds {

// Fast DDS 2.9.1 (Debian 12) fills two member temporaries in
// SecurityManager::match_builtin_endpoints without a lock (upstream 2.10 replaced them with
// proxy pools, eProsima/Fast-DDS#3362). Two remote participants discovered at the same moment on
// two receive threads (SPDP over multicast and over unicast) can overwrite each other's; one
// of the two is then never matched with this participant's handshake endpoints: no handshake,
// no data between them, for good, and nothing logged (issue 13, secured multi-namespace runs).
//
// SerializeSpdpReception wraps every UDPv4 transport of `qos` so that the processing of a
// received datagram holding an SPDP DATA (writer 0x000100c2) runs under one process-wide
// mutex: the discoveries, hence those temporaries, are used by one thread at a time. Other
// datagrams (SEDP, handshakes, user data) are not serialized. Shared-memory transports are
// removed (*shm_removed says how many): wrapped, Fast DDS 2.9's SHM transport made secured
// joins miss their deadline, and unwrapped it would receive SPDP outside the mutex. Returns
// the number of transports wrapped (0 with the builtin transports, left as they are).
int SerializeSpdpReception(eprosima::fastdds::dds::DomainParticipantQos* qos,
                           int* shm_removed = nullptr);

// True when the RTPS message holds a DATA or DATA_FRAG of the SPDP participant writer.
bool HasSpdpData(const uint8_t* msg, size_t size);

// Datagrams processed under that mutex since the start of the process (all participants).
uint64_t SpdpSerializedCount();

}  // namespace p3::dds
