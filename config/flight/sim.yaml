# evp-flight example configuration: light wind with gusts, GPS denied after 60 s.
# Every key of FlightOptions may appear here (see the effective config evp-flight prints).
flight:
  wind:
    mean_m_s: [1.0, 0.5, 0.0]
    gust_sigma_m_s: 0.5
  sensors:
    gps:
      denied_from_s: 60
