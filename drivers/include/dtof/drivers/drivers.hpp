#pragma once
// Everything of dtof::drivers. Not included: capture_folder.hpp (header-only,
// needs dtof::io) and the headers of dtof::sim_camera (simulated_camera.hpp,
// sim_renderer.hpp).
#include "camera.hpp"
#include "capture_sequencer.hpp"
#include "device_role.hpp"
#include "dialect_registry.hpp"
#include "emulated_generator.hpp"
#include "errors.hpp"
#include "replay_camera.hpp"
#include "scpi_dialect.hpp"
#include "scpi_port.hpp"
#include "signal_generator.hpp"
#include "transport.hpp"
#include "usb_camera.hpp"
#include "usb_context.hpp"
#include "usb_device.hpp"
#include "usb_error_text.hpp"
#include "usb_transport.hpp"
#include "usbtmc_device.hpp"
#include "usbtmc_header.hpp"
#include "usbtmc_quirks.hpp"
