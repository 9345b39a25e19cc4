# evp-flight in the simulated flight: real time, light wind.
flight:
  wind:
    mean_m_s: [0.5, 0.3, 0.0]
    gust_sigma_m_s: 0.3
