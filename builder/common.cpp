#include "common.h"

namespace mcgim {

Progress& nullProgress() {
  static Progress progress;
  return progress;
}

}  // namespace mcgim
