// coupling_keygen [--force] NAME: writes a ZeroMQ CURVE key pair for off-machine coupling,
// NAME.key (the secret key, created mode 0600) and NAME.pub (the public key for the partner).
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zmq.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "cosim/core/app.hpp"
#include "cosim/core/errors.hpp"

namespace {

constexpr const char* usage =
    "usage: coupling_keygen [--force] NAME\n"
    "  writes NAME.key (the CURVE secret key, mode 0600: keep it) and NAME.pub (the public key:\n"
    "  give it to the partner), Z85 text; refuses to replace existing files unless --force.\n";

// Writes `text` to a new file of mode `mode`; an existing file is an error unless `replace`.
void write_new_file(const std::string& path, const std::string& text, mode_t mode, bool replace) {
  if (replace && ::unlink(path.c_str()) != 0 && errno != ENOENT)
    throw cosim::InputError("cannot replace '" + path + "': " + std::strerror(errno));
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
  if (fd < 0) {
    if (errno == EEXIST)
      throw cosim::InputError("'" + path + "' exists: give --force to replace it");
    throw cosim::InputError("cannot write '" + path + "': " + std::strerror(errno));
  }
  const bool written = ::write(fd, text.data(), text.size()) == ssize_t(text.size());
  const bool closed = ::close(fd) == 0;
  if (!written || !closed) {
    ::unlink(path.c_str());
    throw cosim::InputError("cannot write '" + path + "' (disk full?)");
  }
}

}  // namespace

int main(int argc, char** argv) {
  return cosim::run_guarded("coupling_keygen", [&] {
    bool force = false;
    std::vector<std::string> names;
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      if (arg == "--help" || arg == "-h") {
        std::fputs(usage, stdout);
        return 0;
      }
      if (arg == "--force")
        force = true;
      else if (!arg.empty() && arg[0] == '-')
        throw cosim::InputError("unknown option '" + arg + "'\n" + usage);
      else
        names.push_back(arg);
    }
    if (names.size() != 1 || names[0].empty()) throw cosim::InputError(usage);
    const std::string& name = names[0];
    char public_key[41], secret_key[41];
    if (zmq_curve_keypair(public_key, secret_key) != 0)
      throw cosim::InternalError("this libzmq has no CURVE support (built without libsodium)");
    const std::string secret_file = name + ".key", public_file = name + ".pub";
    if (!force)  // both refused before either is written
      for (const std::string& file : {secret_file, public_file})
        if (struct stat info{}; ::lstat(file.c_str(), &info) == 0)
          throw cosim::InputError("'" + file + "' exists: give --force to replace it");
    write_new_file(secret_file, std::string(secret_key) + "\n", 0600, force);
    write_new_file(public_file, std::string(public_key) + "\n", 0644, force);
    std::printf("wrote %s (secret, keep it) and %s (public, give it to the partner)\n",
                secret_file.c_str(), public_file.c_str());
    return 0;
  });
}
