// mock_sph: a mocked workpiece partner (SPH side) for the coupling protocol; see --help.
#include <CLI/CLI.hpp>

#include "cosim/core/app.hpp"
#include "cosim/core/errors.hpp"
#include "mock_partner.hpp"

int main(int argc, char** argv) {
  return cosim::run_guarded("mock_sph", [&] {
    CLI::App app{"mock_sph: sends prescribed loads for --windows coupling windows and checks every value "
                 "of the tool's replies (connects to the endpoint by default)"};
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
    cosim::setup_logging("mock_sph", log_level);
    cosim::coupling::mock::finish_command_line(options, channel, cosim::coupling::ChannelRole::connect);
    return cosim::coupling::mock::run_mock_workpiece(options);
  });
}
