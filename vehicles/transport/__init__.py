"""Transports beside the sockets of ``vehicles.mavlink_io``: serial ports, and the link budget
(bytes per second a MAVLink profile needs against what a UART or radio carries)."""
