# evp-camera in the simulated flight: the ground_truth source paces itself on the simulator's
# clock, so the node publishes as soon as an image is rendered, stamped with the capture time.
source: {type: ground_truth, path: config/sim/gt_camera.yaml}
fps: 0
timestamps: raw
image: {width: 640, height: 380, colour: gray, compression: jpeg, jpeg_quality: 90}
