# evp-camera options (evp-camera --config config/camera/default.yaml --source DIR).
# Every key is optional; unknown keys are errors. `evp-camera --print-config` shows them all.
source:
  type: auto          # auto|folder|kitti|tum|euroc|video|v4l2|url
  path: ""            # folder, video file, /dev/videoN or http:// / rtsp:// URL
  loop: false
  folder_fps: 30      # Hz, timestamps of plain folders
image:
  width: 640          # px
  height: 380         # px
  colour: gray        # gray|bgr|rgb (rgb only raw)
  compression: jpeg   # jpeg|raw
  jpeg_quality: 90    # 1..100
fps: 30               # Hz, 0 = as fast as possible
frame_id: camera
timestamps: wall      # wall|source
transport:
  lcm_url: ""         # "" = $LCM_DEFAULT_URL
