// The lease rules of a server of several instances (server/cluster.h), as
// pure functions of what the instances table says.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "store/cluster.h"

namespace tabula::server {

// The instances, other than `me`, whose last heartbeat is older than the lease.
inline std::vector<std::string> gone_instances(const std::vector<store::InstanceRow>& rows,
                                               std::string_view me, std::int64_t now_ms,
                                               std::int64_t lease_ms) {
  std::vector<std::string> gone;
  for (const auto& row : rows) {
    if (row.name != me && row.heartbeat_ms < now_ms - lease_ms) gone.push_back(row.name);
  }
  return gone;
}

// Whether this instance may take the others for gone. Not for a lease after
// its own connection came back: while the database was away nobody could
// beat, so every heartbeat is old then, and the others need their turn to
// renew theirs. `back_at_ms` is when it came back (0: it never lost it).
inline bool may_judge(std::int64_t back_at_ms, std::int64_t now_ms, std::int64_t lease_ms) {
  return back_at_ms == 0 || now_ms - back_at_ms >= lease_ms;
}

}  // namespace tabula::server
