# evp-record in the simulated flight: every channel into logs/.
dir: logs
prefix: sim
channels: ".*"
