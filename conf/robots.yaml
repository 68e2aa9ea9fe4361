source: go1
target: tiangou
cards: [go1, tiangou]
load_margin: 0.2     # model card: the payload figure keeps this torque margin (fraction of the limit)
payload_kg: 40.0     # model card: the payload test (the paper's 40 kg)
