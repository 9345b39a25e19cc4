settings: config/sim/slam_settings.yaml
threading: async
image_queue_capacity: 2
