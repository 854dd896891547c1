#pragma once

#include <stdexcept>

namespace rl::db {

class DbError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace rl::db
