#include "lift/common/process.h"

#include <sys/resource.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "lift/common/logging.h"

namespace lift {

Status SetNiceness(int niceness) {
  if (niceness < 0 || niceness > 19) {
    return Status::InvalidArgument("niceness " + std::to_string(niceness) + " is outside 0-19");
  }
  if (niceness == 0) return Status::Ok();
  if (setpriority(PRIO_PROCESS, 0, niceness) != 0) {
    return Status::Unavailable(std::string("setpriority: ") + std::strerror(errno));
  }
  return Status::Ok();
}

void LogNiceness(const Status& applied, const char* field, int niceness) {
  if (!applied.ok()) {
    Log()->warn("{} {} not applied: {}", field, niceness, applied.ToString());
  } else if (niceness > 0) {
    Log()->info("niceness {}", niceness);
  }
}

}  // namespace lift
