// mock_fem: a mocked tool partner (FEM side) for the coupling protocol; see --help.
#include <CLI/CLI.hpp>

#include "cosim/core/app.hpp"
#include "cosim/core/errors.hpp"
#include "mock_partner.hpp"

int main(int argc, char** argv) {
  return cosim::run_guarded("mock_fem", [&] {
    CLI::App app{"mock_fem: serves a ring-shaped tool boundary and answers every coupling window "
                 "by a known formula of the received loads (binds the endpoint by default)"};
    cosim::coupling::mock::MockOptions options;
    cosim::coupling::mock::ChannelCommandLine channel;
    std::string log_level = "info";
    cosim::coupling::mock::add_command_line(app, options, channel);
    app.add_option("--log-level", log_level, "trace, debug, info, warn, error");
    try {
      app.parse(argc, argv);
    } catch (const CLI::ParseError& error) {
      if (error.get_exit_code() == 0) return app.exit(error);
      throw cosim::InputError(error.what());
    }
    cosim::setup_logging("mock_fem", log_level);
    cosim::coupling::mock::finish_command_line(options, channel, cosim::coupling::ChannelRole::bind);
    return cosim::coupling::mock::run_mock_tool(options);
  });
}
