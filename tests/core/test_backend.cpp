// Backend selection: cpu, cuda, auto and bad requests; the device number and the visible devices.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "cosim/core/backend.hpp"
#include "cosim/core/errors.hpp"

namespace cosim {
namespace {

TEST(BackendSelection, CpuIsAlwaysAvailable) {
  const Backend backend = select_backend("cpu");
  EXPECT_EQ(backend.kind(), BackendKind::cpu);
  EXPECT_NE(backend.description().find("cpu"), std::string::npos);
  EXPECT_NO_THROW(backend.synchronize());
}

TEST(BackendSelection, AutoPicksCudaExactlyWhenAGpuIsPresent) {
  const Backend backend = select_backend("auto");
  const bool gpu = cuda_compiled() && cuda_device_count() > 0;
  EXPECT_EQ(backend.kind(), gpu ? BackendKind::cuda : BackendKind::cpu);
}

TEST(BackendSelection, CudaWithoutGpuIsABadInputError) {
  if (cuda_compiled() && cuda_device_count() > 0) {
    const Backend backend = select_backend("cuda");
    EXPECT_EQ(backend.kind(), BackendKind::cuda);
    EXPECT_FALSE(backend.device_name().empty());
    EXPECT_THROW(select_backend("cuda", cuda_device_count()), InputError);
    return;
  }
  EXPECT_THROW(select_backend("cuda"), InputError);
}

TEST(BackendSelection, UnknownNameNamesTheAllowedValues) {
  try {
    select_backend("gpu");
    FAIL() << "expected InputError";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("cpu, cuda, auto"), std::string::npos);
    EXPECT_EQ(error.exit_code(), 2);
  }
}

TEST(DeviceSelection, OnTheCpuTheDeviceIsIgnoredButKept) {
  const Backend backend = select_backend("cpu", 5);
  EXPECT_EQ(backend.kind(), BackendKind::cpu);
  EXPECT_EQ(backend.device(), -1);
  EXPECT_EQ(backend.requested_device(), 5);
  EXPECT_TRUE(backend.pci_bus_id().empty());
  EXPECT_EQ(Backend::cpu().requested_device(), -1);
}

TEST(DeviceSelection, AMissingDeviceIsBadInputNamingItAndTheCount) {
  const int count = cuda_device_count();
  const int missing = count + 7;
  try {
    select_backend("cuda", missing);
    FAIL() << "expected InputError for device " << missing;
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_EQ(error.exit_code(), 2);
    EXPECT_NE(message.find("device " + std::to_string(missing)), std::string::npos) << message;
    const std::string expected = !cuda_compiled() ? "this build has no CUDA backend"
                                 : count == 0 ? "no CUDA device is visible (CUDA_VISIBLE_DEVICES"
                                              : std::to_string(count) + " device(s) are visible";
    EXPECT_NE(message.find(expected), std::string::npos) << message;
  }
}

TEST(DeviceSelection, EveryVisibleDeviceIsListedWithItsPciBusId) {
  const std::vector<CudaDeviceInfo> devices = cuda_devices();
  ASSERT_EQ(int(devices.size()), cuda_device_count());
  const std::string listing = describe_cuda_devices();
  EXPECT_EQ(listing.rfind("cuda devices visible: " + std::to_string(devices.size()) + " (", 0), 0u)
      << listing;
  for (const CudaDeviceInfo& device : devices) {
    const Backend backend = select_backend("cuda", device.index);
    EXPECT_EQ(backend.device(), device.index);
    EXPECT_EQ(backend.device_name(), device.name);
    EXPECT_EQ(backend.pci_bus_id(), device.pci_bus_id);
    // domain:bus:device.function, "0000:19:00.0"
    EXPECT_EQ(std::count(device.pci_bus_id.begin(), device.pci_bus_id.end(), ':'), 2)
        << device.pci_bus_id;
    EXPECT_EQ(device.pci_bus_id.rfind('.'), device.pci_bus_id.size() - 2) << device.pci_bus_id;
    EXPECT_GT(device.memory_bytes, 1e9);
    EXPECT_NE(listing.find("device " + std::to_string(device.index) + ": " + device.name +
                           ", PCI " + device.pci_bus_id),
              std::string::npos)
        << listing;
  }
}

}  // namespace
}  // namespace cosim
