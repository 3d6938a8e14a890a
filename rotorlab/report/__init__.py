"""rotorlab.report"""
