// coupling_keygen NAME: writes a ZeroMQ CURVE key pair for off-machine coupling, NAME.key (the
// secret key, mode 0600) and NAME.pub (the public key to give the partner), Z85 text.
#include <sys/stat.h>
#include <zmq.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "cosim/core/app.hpp"
#include "cosim/core/errors.hpp"

int main(int argc, char** argv) {
  return cosim::run_guarded("coupling_keygen", [&] {
    if (argc != 2)
      throw cosim::InputError("usage: coupling_keygen NAME (writes NAME.key, NAME.pub)");
    const std::string name = argv[1];
    char public_key[41], secret_key[41];
    if (zmq_curve_keypair(public_key, secret_key) != 0)
      throw cosim::InternalError("this libzmq has no CURVE support (built without libsodium)");
    const std::string secret_file = name + ".key", public_file = name + ".pub";
    {
      std::ofstream secret(secret_file);
      if (!secret) throw cosim::InputError("cannot write '" + secret_file + "'");
      secret << secret_key << "\n";
    }
    ::chmod(secret_file.c_str(), 0600);
    std::ofstream pub(public_file);
    if (!pub) throw cosim::InputError("cannot write '" + public_file + "'");
    pub << public_key << "\n";
    std::printf("wrote %s (secret, keep it) and %s (public, give it to the partner)\n",
                secret_file.c_str(), public_file.c_str());
    return 0;
  });
}
