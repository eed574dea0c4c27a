// One concern: reading a pinocchio::Model from Pinocchio's own binary archive (the heavy Boost
// serialization headers stay in this translation unit).
#include <boost/asio/streambuf.hpp>

#include "pinocchio/serialization.hpp"
#include "plant.hpp"

namespace uvms_native {

pinocchio::Model model_from_binary(const std::string &bytes) {
  boost::asio::streambuf buffer;
  std::ostream(&buffer).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  pinocchio::Model model;
  try {
    model.loadFromBinary(buffer);
  } catch (const std::exception &exc) {
    throw InputError("model", std::string("is not a pinocchio.Model binary archive (") + exc.what() + ")");
  }
  return model;
}

}  // namespace uvms_native
