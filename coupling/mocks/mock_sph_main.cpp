// mock_sph: a mocked workpiece partner (SPH side) of the coupling protocol; see --help.
#include "mock_partner.hpp"

int main(int argc, char** argv) { return cosim::coupling::mock::mock_main(argc, argv, false); }
