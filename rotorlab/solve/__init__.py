"""rotorlab.solve"""
