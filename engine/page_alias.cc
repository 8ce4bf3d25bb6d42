#include "engine/page_alias.h"

#include <sys/mman.h>

namespace cellar {

void PageAlias::Reset() {
  if (data_ != nullptr) ::munmap(data_, bytes_);
  data_ = nullptr;
  bytes_ = 0;
}

}  // namespace cellar
